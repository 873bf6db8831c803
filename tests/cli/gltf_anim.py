#!/usr/bin/env python3
"""An animated, rigged glTF for chibify, and the check that its clip plays on the SD character.

Independent of chibi's code (its own GLB reader and writer, quaternions, sampler interpolation and
skinning: joint world x inverse bind matrix x weights).

  gltf_anim.py make SD.glb OUT.glb   chibi's own SD human renamed to Mixamo names, rest rotations
                                     on six joints (the world positions and the mesh unchanged, the
                                     children's translations and the inverse bind matrices redone),
                                     and a clip: shoulder and elbow rotations (LINEAR), the right
                                     elbow's (CUBICSPLINE), a knee's (STEP), the hips' translation
  gltf_anim.py check IN.glb SD.glb   poses both at the keys and between them and compares
"""
import math
import struct
import sys

from glb import load, save

# ---- the container (load, save: glb.py)

SIZES = {5120: ("b", 1), 5121: ("B", 1), 5122: ("h", 2), 5123: ("H", 2), 5125: ("I", 4), 5126: ("f", 4)}
COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def accessor(j, bin_, a):
    acc = j["accessors"][a]
    view = j["bufferViews"][acc["bufferView"]]
    fmt, size = SIZES[acc["componentType"]]
    n = COMPONENTS[acc["type"]]
    stride = view.get("byteStride", size * n)
    base = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    out = []
    for e in range(acc["count"]):
        v = list(struct.unpack_from("<%d%s" % (n, fmt), bin_, base + e * stride))
        if acc.get("normalized"):
            v = [max(x / {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0}[acc["componentType"]], -1.0) for x in v]
        out.append(v)
    return out


def append(j, bin_, values, type_, minmax=False):
    while len(bin_) % 4:
        bin_.append(0)
    flat = [x for v in values for x in v]
    j["bufferViews"].append({"buffer": 0, "byteOffset": len(bin_), "byteLength": 4 * len(flat)})
    bin_ += struct.pack("<%df" % len(flat), *flat)
    acc = {"bufferView": len(j["bufferViews"]) - 1, "componentType": 5126, "count": len(values), "type": type_}
    if minmax:
        acc["min"] = [min(v[k] for v in values) for k in range(len(values[0]))]
        acc["max"] = [max(v[k] for v in values) for k in range(len(values[0]))]
    j["accessors"].append(acc)
    return len(j["accessors"]) - 1


# ---- quaternions (x y z w) and 4x4 matrices (row lists)


def qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return [aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz]


def qaxis(axis, deg):
    n = math.sqrt(sum(x * x for x in axis))
    s = math.sin(math.radians(deg) / 2)
    return [axis[0] / n * s, axis[1] / n * s, axis[2] / n * s, math.cos(math.radians(deg) / 2)]


def qnorm(q):
    n = math.sqrt(sum(x * x for x in q))
    return [x / n for x in q]


def qmat(q):
    x, y, z, w = qnorm(q)
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]


def slerp(a, b, u):
    d = sum(x * y for x, y in zip(a, b))
    if d < 0:
        b, d = [-x for x in b], -d
    if d > 0.9995:
        return qnorm([x + u * (y - x) for x, y in zip(a, b)])
    th = math.acos(d)
    return [(math.sin((1 - u) * th) * x + math.sin(u * th) * y) / math.sin(th) for x, y in zip(a, b)]


def trs(t, q, s):
    R = qmat(q)
    return [[R[r][c] * s[c] for c in range(3)] + [t[r]] for r in range(3)] + [[0, 0, 0, 1]]


def mmul(A, B):
    return [[sum(A[r][k] * B[k][c] for k in range(4)) for c in range(4)] for r in range(4)]


def apply(M, p):
    return [sum(M[r][k] * p[k] for k in range(3)) + M[r][3] for r in range(3)]


def sub(a, b):
    return [x - y for x, y in zip(a, b)]


def norm(a):
    return math.sqrt(sum(x * x for x in a))


def angle(a, b):
    c = sum(x * y for x, y in zip(a, b)) / (norm(a) * norm(b))
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


# ---- posing a file: its own nodes, clip and skin


def parents(j):
    return {c: p for p, n in enumerate(j["nodes"]) for c in n.get("children", [])}


def sample(j, bin_, anim, t):
    """node -> {path: value} of the clip at time t (LINEAR slerp / lerp, STEP, CUBICSPLINE Hermite)."""
    out = {}
    for ch in anim["channels"]:
        sm = anim["samplers"][ch["sampler"]]
        times = [v[0] for v in accessor(j, bin_, sm["input"])]
        vals = accessor(j, bin_, sm["output"])
        mode = sm.get("interpolation", "LINEAR")
        path = ch["target"]["path"]
        k = 0
        while k + 1 < len(times) and times[k + 1] <= t:
            k += 1
        if t <= times[0] or k + 1 >= len(times):
            i = 0 if t <= times[0] else len(times) - 1
            v = vals[3 * i + 1] if mode == "CUBICSPLINE" else vals[i]
        else:
            dt = times[k + 1] - times[k]
            u = (t - times[k]) / dt
            if mode == "STEP":
                v = vals[k]
            elif mode == "LINEAR":
                v = slerp(vals[k], vals[k + 1], u) if path == "rotation" else [
                    a + u * (b - a) for a, b in zip(vals[k], vals[k + 1])]
            else:
                p0, m0 = vals[3 * k + 1], [x * dt for x in vals[3 * k + 2]]
                p1, m1 = vals[3 * k + 4], [x * dt for x in vals[3 * k + 3]]
                h = [2 * u ** 3 - 3 * u ** 2 + 1, u ** 3 - 2 * u ** 2 + u, -2 * u ** 3 + 3 * u ** 2, u ** 3 - u ** 2]
                v = [h[0] * a + h[1] * b + h[2] * c + h[3] * d for a, b, c, d in zip(p0, m0, p1, m1)]
        if path == "rotation":
            v = qnorm(v)
        out.setdefault(ch["target"]["node"], {})[path] = v
    return out


def world(j, pose):
    par = parents(j)
    cache = {}

    def w(i):
        if i not in cache:
            n = j["nodes"][i]
            p = pose.get(i, {})
            L = trs(p.get("translation", n.get("translation", [0, 0, 0])), p.get("rotation", n.get("rotation", [0, 0, 0, 1])),
                    p.get("scale", n.get("scale", [1, 1, 1])))
            cache[i] = L if i not in par else mmul(w(par[i]), L)
        return cache[i]
    return [w(i) for i in range(len(j["nodes"]))]


def skinned(j, bin_, W):
    """The mesh's vertices as the skin puts them: sum of weight x joint world x inverse bind."""
    skin = j["skins"][0]
    ibm = [[[m[4 * c + r] for c in range(4)] for r in range(4)] for m in accessor(j, bin_, skin["inverseBindMatrices"])]
    J = [mmul(W[n], ibm[k]) for k, n in enumerate(skin["joints"])]
    prim = j["meshes"][0]["primitives"][0]["attributes"]
    P, JS, WS = (accessor(j, bin_, prim[a]) for a in ("POSITION", "JOINTS_0", "WEIGHTS_0"))
    out = []
    for p, js, ws in zip(P, JS, WS):
        q = [0.0, 0.0, 0.0]
        for jj, ww in zip(js, ws):
            if ww > 0:
                q = [a + ww * b for a, b in zip(q, apply(J[int(jj)], p))]
        out.append(q)
    return out, JS, WS


def index(j, name):
    return [n.get("name") for n in j["nodes"]].index(name)


# ---- make

M = "mixamorig:"
NAMES = {"pelvis": "Hips", "spine": "Spine", "chest": "Spine2", "neck": "Head", "head": "HeadTop_End"}
for side, mix in (("_l", "Left"), ("_r", "Right")):
    for t, m in (("shoulder", "Arm"), ("elbow", "ForeArm"), ("wrist", "Hand"), ("hip", "UpLeg"), ("knee", "Leg"),
                 ("ankle", "Foot")):
        NAMES[t + side] = mix + m
REST = {"Hips": ([0, 1, 0], 30), "Spine": ([1, 0, 0], 10), "LeftArm": ([0, 0, 1], -40), "LeftForeArm": ([0, 1, 0], 25),
        "RightForeArm": ([1, 1, 0], 50), "LeftLeg": ([1, 0, 0], -20)}
KEYS = [0.0, 1.0, 2.0]
HIPS_MOVE = [[0, 0, 0], [0.02, -0.04, 0.25], [0.04, 0.0, 0.5]]  # added to the hips' rest translation


def make(src, dst):
    j, bin_ = load(src)
    for n in j["nodes"][1:]:
        n["name"] = M + NAMES[n["name"]]
    par = parents(j)
    skin = j["skins"][0]
    # world positions (the SD human's joints are translations only)
    pos = {}
    for i in skin["joints"]:
        p, k = [0.0, 0.0, 0.0], i
        while k is not None:
            p = [a + b for a, b in zip(p, j["nodes"][k].get("translation", [0, 0, 0]))]
            k = par.get(k)
        pos[i] = p
    # rest rotations: each joint's world linear part, translations re-expressed in the parent's
    lin = {}
    done = []
    while len(done) < len(skin["joints"]):
        for i in skin["joints"]:
            if i not in done and (i not in par or par[i] in done):
                done.append(i)
    for i in done:
        name = j["nodes"][i]["name"][len(M):]
        q = qaxis(*REST[name]) if name in REST else [0, 0, 0, 1]
        R = qmat(q)
        if name in REST:
            j["nodes"][i]["rotation"] = q
        if i in par:
            P = lin[par[i]]
            d = sub(pos[i], pos[par[i]])
            j["nodes"][i]["translation"] = [sum(P[r][c] * d[r] for r in range(3)) for c in range(3)]  # P^T d
            lin[i] = [[sum(P[r][k] * R[k][c] for k in range(3)) for c in range(3)] for r in range(3)]
        else:
            lin[i] = R
    ibm = []
    for i in skin["joints"]:
        L = lin[i]
        t = [-sum(L[r][c] * pos[i][r] for r in range(3)) for c in range(3)]  # -L^T x
        ibm.append([L[0][0], L[0][1], L[0][2], 0, L[1][0], L[1][1], L[1][2], 0, L[2][0], L[2][1], L[2][2], 0,
                    t[0], t[1], t[2], 1])  # column-major: [L^T | -L^T x]
    skin["inverseBindMatrices"] = append(j, bin_, ibm, "MAT4")
    # the clip
    def rest_q(name):
        return j["nodes"][index(j, M + name)].get("rotation", [0, 0, 0, 1])
    channels, samplers = [], []

    def channel(name, path, mode, values):
        times = append(j, bin_, [[t] for t in KEYS], "SCALAR", True)
        out = append(j, bin_, values, "VEC4" if path == "rotation" else "VEC3")
        samplers.append({"input": times, "output": out, "interpolation": mode})
        channels.append({"sampler": len(samplers) - 1, "target": {"node": index(j, M + name), "path": path}})
    def bend(name, child):  # an axis across the bone, in the joint's own frame (a bend, not a twist)
        d = j["nodes"][index(j, M + child)]["translation"]
        u = [0.3, 1, 0.2]
        return [d[1] * u[2] - d[2] * u[1], d[2] * u[0] - d[0] * u[2], d[0] * u[1] - d[1] * u[0]]
    channel("LeftArm", "rotation", "LINEAR",
            [qmul(rest_q("LeftArm"), qaxis(bend("LeftArm", "LeftForeArm"), a)) for a in (0, 70, 40)])
    channel("LeftForeArm", "rotation", "LINEAR",
            [qmul(rest_q("LeftForeArm"), qaxis(bend("LeftForeArm", "LeftHand"), a)) for a in (0, 90, 30)])
    cubic = []
    for a in (0, -60, -20):
        cubic += [[0, 0, 0, 0], qmul(rest_q("RightForeArm"), qaxis(bend("RightForeArm", "RightHand"), a)), [0, 0, 0, 0]]
    channel("RightForeArm", "rotation", "CUBICSPLINE", cubic)
    channel("LeftLeg", "rotation", "STEP", [qmul(rest_q("LeftLeg"), qaxis([1, 0, 0], a)) for a in (0, 45, 10)])
    hips = j["nodes"][index(j, M + "Hips")]["translation"]
    channel("Hips", "translation", "LINEAR", [[h + m for h, m in zip(hips, mv)] for mv in HIPS_MOVE])
    j["animations"] = [{"name": "wave and walk", "channels": channels, "samplers": samplers}]
    save(dst, j, bin_)


# ---- check


def check(src, sd):
    a, ab = load(src)
    b, bb = load(sd)
    names = lambda j: [n.get("name") for n in j["nodes"]]
    assert sorted(names(a)[1:]) == sorted(names(b)[1:]), "joint names differ"
    # rest rotations kept
    for name in REST:
        qa = a["nodes"][index(a, M + name)]["rotation"]
        qb = b["nodes"][index(b, M + name)].get("rotation", [0, 0, 0, 1])
        assert min(norm(sub(qa, qb)), norm([x + y for x, y in zip(qa, qb)])) < 1e-5, (name, "rest rotation", qa, qb)
    assert len(b.get("animations", [])) == 1 and len(b["animations"][0]["channels"]) == 5, b.get("animations")
    modes = sorted(s["interpolation"] for s in b["animations"][0]["samplers"])
    assert modes == ["CUBICSPLINE", "LINEAR", "LINEAR", "LINEAR", "STEP"], modes
    # the rest pose: the skin gives the mesh back, the joints where the file's nodes put them
    for j, bin_ in ((a, ab), (b, bb)):
        V, _, _ = skinned(j, bin_, world(j, {}))
        P = accessor(j, bin_, j["meshes"][0]["primitives"][0]["attributes"]["POSITION"])
        err = max(norm(sub(p, q)) for p, q in zip(V, P))
        assert err < 1e-5, ("the rest pose does not give the mesh back", err)
    wa0, wb0 = world(a, {}), world(b, {})
    org = lambda W, j, name: [W[index(j, M + name)][r][3] for r in range(3)]
    leg = lambda W, j: sum(norm(sub(org(W, j, s + "UpLeg"), org(W, j, s + "Leg"))) + norm(sub(org(W, j, s + "Leg"), org(W, j, s + "Foot")))
                           for s in ("Left", "Right"))
    k = leg(wb0, b) / leg(wa0, a)
    assert abs(k - 1) > 0.05, ("the legs did not change; the test shows nothing", k)
    report = ["leg scale %.4f" % k]
    for t in (0.5, 1.0, 1.5, 2.0):
        wa, wb = world(a, sample(a, ab, a["animations"][0], t)), world(b, sample(b, bb, b["animations"][0], t))
        # limbs point where the input's do (joint to joint, and the skinned mesh's forearm)
        for p, c in (("LeftArm", "LeftForeArm"), ("LeftForeArm", "LeftHand"), ("RightForeArm", "RightHand"),
                     ("LeftLeg", "LeftFoot"), ("Spine", "Spine2")):
            da, db = sub(org(wa, a, c), org(wa, a, p)), sub(org(wb, b, c), org(wb, b, p))
            d0 = sub(org(wa0, a, c), org(wa0, a, p))
            assert angle(da, db) < 2.0, (t, p, c, "SD limb off the input's by", angle(da, db))
            if t == 1.0 and p in ("LeftForeArm", "RightForeArm", "LeftArm"):
                assert angle(da, d0) > 30, (p, "the clip hardly moves it; the test shows nothing", angle(da, d0))
        report.append("t=%g: forearm %.2f deg" % (t, angle(sub(org(wa, a, "LeftHand"), org(wa, a, "LeftForeArm")),
                                                         sub(org(wb, b, "LeftHand"), org(wb, b, "LeftForeArm")))))
        # the mesh: the vertices the left forearm holds (weight >= 0.9), seen from the elbow
        dirs = []
        for j, bin_, W in ((a, ab, wa), (b, bb, wb)):
            V, JS, WS = skinned(j, bin_, W)
            fa = j["skins"][0]["joints"].index(index(j, M + "LeftForeArm"))
            pts = [v for v, js, ws in zip(V, JS, WS) if any(int(x) == fa and y >= 0.9 for x, y in zip(js, ws))]
            assert len(pts) > 10, ("too few forearm vertices", len(pts))
            c = [sum(p[i] for p in pts) / len(pts) for i in range(3)]
            dirs.append(sub(c, org(W, j, "LeftForeArm")))
        assert angle(*dirs) < 5.0, (t, "the SD mesh's forearm is off the input's by", angle(*dirs))
        report.append("mesh %.2f deg" % angle(*dirs))
        # the hips: their move from the rest, scaled by the leg scale
        ma, mb = sub(org(wa, a, "Hips"), org(wa0, a, "Hips")), sub(org(wb, b, "Hips"), org(wb0, b, "Hips"))
        assert norm(ma) > 0.01, ("the hips do not move", t)
        err = norm(sub(mb, [k * x for x in ma]))
        assert err < 1e-4 * max(1.0, norm(ma)), (t, "hips moved", mb, "expected", [k * x for x in ma])
    print("ok: " + ", ".join(report))


if __name__ == "__main__":
    {"make": make, "check": check}[sys.argv[1]](sys.argv[2], sys.argv[3])
