#!/usr/bin/env bash
# chibify's glTF output checked by the Khronos glTF validator (npm gltf-validator, run with node):
# 0 errors and 0 warnings on the built-in samples and on shared characters (plain, with UVs, with
# materials and textures, Z up), plus the container's layout and the error contract; and loaded by
# three.js's GLTFLoader (npm three, tests/cli/load_three.mjs): SkinnedMeshes with a bone per joint
# and the vertex count written, the elbow posed through three.js's own skinning.
# usage: test_gltf.sh CHIBIFY MESHES_DIR WORK_DIR NPM_PREFIX
# Exit code 77 (skipped) when node or npm is missing or the npm packages cannot be installed.
set -u
chibify=$1 meshes=$2 work=$3 npm_prefix=$4
here=$(cd "$(dirname "$0")" && pwd)
skip() { echo "SKIPPED: $*"; exit 77; }
command -v node >/dev/null || skip "node is not installed (Debian: nodejs)"
command -v npm >/dev/null || skip "npm is not installed (Debian: npm)"
validator=$npm_prefix/node_modules/gltf-validator
three=$npm_prefix/node_modules/three
three_version=0.187.0  # pinned: GLTFLoader and SkinnedMesh.applyBoneTransform as tested
if [ ! -f "$validator/package.json" ] || [ "$(node -p "require('$three/package.json').version" 2>/dev/null)" != $three_version ]; then
  mkdir -p "$npm_prefix"
  npm install --prefix "$npm_prefix" --no-audit --no-fund --loglevel=error gltf-validator three@$three_version \
    >"$npm_prefix/install.log" 2>&1 ||
    skip "npm could not install gltf-validator and three (no registry?): $(grep -m1 . "$npm_prefix/install.log")"
fi
echo "gltf-validator $(node -p "require('$validator/package.json').version"), three $(node -p "require('$three/package.json').version")"

rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAILED: $*"; }
check() { if eval "$2"; then ok; else bad "$1"; fi; }

# every output, validated at the end
files=()
make() {  # make NAME OUT ARGS...: runs chibify, expects exit 0 and the file
  local name=$1 out=$2; shift 2
  "$chibify" "$@" -o "$out" --quiet 2>err.txt
  local rc=$?
  check "$name: exit 0 ($(head -c 300 err.txt))" "[ $rc -eq 0 ] && [ -s $out ]"
  check "$name: no temporary files left" "[ -z \"\$(ls | grep chibi-tmp)\" ]"
  files+=("$out")
}

# 1. the built-in samples, both containers
make "sample human glb" human.glb --sample human --save-deformed-skeleton human_sd.skel --report human.json
make "sample human gltf" human.gltf --sample human
make "sample quadruped glb" quadruped.glb --sample quadruped --save-deformed-skeleton quadruped_sd.skel --report quadruped.json

# 2. shared characters: no UVs (homer), UVs without material (spot), two materials with a JPEG
# and a PNG texture (frankie), and homer turned Z up
have_meshes=0
if [ -f "$meshes/homer.obj" ] && [ -f "$meshes/spot.obj" ]; then
  have_meshes=1
  make "homer" homer.glb "$meshes/homer.obj" --template human
  make "spot" spot.gltf "$meshes/spot.obj" --template quadruped
  python3 - "$meshes/homer.obj" homer_z.obj <<'PY'
import sys
with open(sys.argv[2], "w") as out:
    for line in open(sys.argv[1]):
        if line.startswith("v "):
            x, y, z = map(float, line.split()[1:4])
            line = "v %.9g %.9g %.9g\n" % (x, -z, y)  # up becomes +Z
        out.write(line)
PY
  make "homer Z up" homer_z.glb homer_z.obj --template human --up z
  if [ -f "$meshes/frankie.obj" ]; then
    make "frankie (textures)" frankie.glb "$meshes/frankie.obj" --trust-skeleton
  fi
else
  echo "SKIPPED (shared characters): $meshes has no homer.obj and spot.obj"
fi

# 2b. glTF input: characters written as glTF by tests/cli/obj_to_gltf.py (independent of chibi):
# the sample human's input as .glb, homer as .glb (the same SD result as from its OBJ), spot as
# .gltf with UVs and an external .bin; their two materials carried to the output
obj2gltf="python3 $here/obj_to_gltf.py"
"$chibify" --sample human --save-input sample_in.obj -o sample_out.obj --quiet 2>err.txt
$obj2gltf sample_in.obj sample_in.glb && $obj2gltf sample_in.obj sample_in.gltf
make "glb input (the sample human)" from_glb.glb sample_in.glb --template human
"$chibify" sample_in.obj -o from_obj.obj --template human --quiet 2>err.txt
"$chibify" sample_in.gltf -o from_gltf.obj --template human --quiet 2>>err.txt
python3 - from_obj.obj from_gltf.obj <<'PY' >py_in.txt 2>&1
import sys
def verts(p):
    return [tuple(map(float, l.split()[1:4])) for l in open(p) if l.startswith("v ")]
a, b = verts(sys.argv[1]), verts(sys.argv[2])
assert len(a) == len(b), (len(a), len(b))
h = max(p[1] for p in a) - min(p[1] for p in a)
d = max(max(abs(x - y) for x, y in zip(p, q)) for p, q in zip(a, b))
assert d < 1e-3 * h, ("the SD human from .gltf differs from the one from its OBJ by", d / h, "of its height")
print("ok: within", "%.1g" % (d / h), "of its height")
PY
rc=$?
check "the SD human from .gltf is the one from the OBJ ($(tail -1 py_in.txt))" "[ $rc -eq 0 ]"
if [ $have_meshes -eq 1 ]; then
  $obj2gltf "$meshes/homer.obj" homer_in.glb
  make "glb input (homer)" homer_from_glb.glb homer_in.glb --template human
  $obj2gltf "$meshes/spot.obj" spot_in.gltf --uv --external
  make "gltf input with UVs and an external .bin (spot)" spot_from_gltf.glb spot_in.gltf --template quadruped
fi
# a real exporter's glTF: Debian's assimp (assimp-utils) converts frankie (two materials, a JPEG and
# a PNG texture as files beside the .glb); its textures are embedded in the SD output
if [ $have_meshes -eq 1 ] && [ -f "$meshes/frankie.obj" ] && command -v assimp >/dev/null; then
  cp "$meshes"/frankie_skin.jpg "$meshes"/frankie_tail.png .
  assimp export "$meshes/frankie.obj" frankie_assimp.glb -fglb2 >assimp.txt 2>&1
  "$chibify" frankie_assimp.glb -o frankie_from_assimp.glb --trust-skeleton --quiet 2>err.txt
  rc=$?
  check "assimp's frankie.glb: exit 0 ($(head -c 300 err.txt))" "[ $rc -eq 0 ] && [ -s frankie_from_assimp.glb ]"
  node "$here/validate_gltf.js" "$validator" frankie_from_assimp.glb >validator_assimp.txt 2>&1
  rc=$?
  cat validator_assimp.txt
  check "assimp's frankie: 0 errors and 0 warnings" "[ $rc -eq 0 ] && grep -q ' 0 errors, 0 warnings' validator_assimp.txt"
  python3 - frankie_from_assimp.glb <<'PY' >py_assimp.txt 2>&1
import json, struct, sys
b = open(sys.argv[1], "rb").read()
j = json.loads(b[20:20 + struct.unpack("<I", b[12:16])[0]])
names = [m["name"] for m in j["materials"]]
assert "skin" in names and "tail" in names, names
assert sorted(i["mimeType"] for i in j["images"]) == ["image/jpeg", "image/png"], j.get("images")
print("ok")
PY
  rc=$?
  check "assimp's frankie: its materials and both textures carried ($(tail -1 py_assimp.txt))" "[ $rc -eq 0 ]"
else
  echo "SKIPPED (assimp's glTF): no assimp (Debian: assimp-utils) or no frankie.obj"
fi
# malformed glTF input: exit 2, one line naming the file, nothing written
head -c 2000 sample_in.glb >truncated.glb
printf '{"asset":{"version":"2.0"},}' >bad_json.gltf
python3 - sample_in.gltf range.gltf <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
d["accessors"][0]["count"] *= 2
json.dump(d, open(sys.argv[2], "w"))
PY
for f in truncated.glb bad_json.gltf range.gltf; do
  "$chibify" $f -o bad_out.glb --quiet 2>err.txt
  rc=$?
  check "malformed $f: exit 2, one line naming it, nothing written ($(head -c 200 err.txt))" \
    "[ $rc -eq 2 ] && [ ! -e bad_out.glb ] && [ \$(wc -l <err.txt) -eq 1 ] && grep -q 'read_gltf.*$f' err.txt"
done
grep -q "accessors\[0\]" err.txt || bad "range.gltf: the message names accessors[0] ($(cat err.txt))"

# 2c. skinned glTF input: chibi's own SD human (human.glb) with its joints renamed to Mixamo and
# rigify names (rigify without a head-top joint) and a two-joint finger added under the left hand,
# fed back at 1.8 heads: its skin is used (no embedding), mapped by name, the output keeps the joint names and
# hierarchy, the finger follows the forearm's turn and scale, and the validator passes
python3 - human.glb <<'PY' >py_rig.txt 2>&1
import json, struct, sys
def load(path):
    b = open(path, "rb").read()
    jlen = struct.unpack("<I", b[12:16])[0]
    return json.loads(b[20:20 + jlen]), bytearray(b[28 + jlen:])
def save(path, j, bin_):
    t = json.dumps(j, separators=(",", ":")).encode()
    t += b" " * (-len(t) % 4)
    while len(bin_) % 4:
        bin_.append(0)
    open(path, "wb").write(b"glTF" + struct.pack("<II", 2, 28 + len(t) + len(bin_)) + struct.pack("<I", len(t)) +
                           b"JSON" + t + struct.pack("<I", len(bin_)) + b"BIN\0" + bytes(bin_))
names = {"mixamo": {"pelvis": "Hips", "spine": "Spine", "chest": "Spine2", "neck": "Head", "head": "HeadTop_End"},
         "rigify": {"pelvis": "DEF-spine", "spine": "DEF-spine.001", "chest": "DEF-spine.003", "neck": "DEF-spine.006",
                    "head": "DEF-spine.007"}}
for side, mix, rig in (("_l", "Left", ".L"), ("_r", "Right", ".R")):
    for t, m, r in (("shoulder", "Arm", "upper_arm"), ("elbow", "ForeArm", "forearm"), ("wrist", "Hand", "hand"),
                    ("hip", "UpLeg", "thigh"), ("knee", "Leg", "shin"), ("ankle", "Foot", "foot")):
        names["mixamo"][t + side] = mix + m
        names["rigify"][t + side] = "DEF-" + r + rig
prefix = {"mixamo": "mixamorig:", "rigify": ""}
finger = {"mixamo": ("mixamorig:LeftHandIndex1", "mixamorig:LeftHandIndex2"), "rigify": ("DEF-f_index.01.L", "DEF-f_index.02.L")}
for conv in ("mixamo", "rigify"):
    j, bin_ = load(sys.argv[1])
    for n in j["nodes"][1:]:
        n["name"] = prefix[conv] + names[conv][n["name"]]
    hand = [n["name"] for n in j["nodes"]].index(prefix[conv] + names[conv]["wrist_l"])
    fore = [n["name"] for n in j["nodes"]].index(prefix[conv] + names[conv]["elbow_l"])
    # the finger: along the forearm from the hand, 0.04 then 0.03 of a unit
    d = j["nodes"][hand]["translation"]
    l = sum(x * x for x in d) ** 0.5
    step = [x / l for x in d]
    skin = j["skins"][0]
    for k, (name, length) in enumerate(zip(finger[conv], (0.04, 0.03))):
        j["nodes"].append({"name": name, "translation": [length * x for x in step]})
        parent = hand if k == 0 else len(j["nodes"]) - 2
        j["nodes"][parent].setdefault("children", []).append(len(j["nodes"]) - 1)
        skin["joints"].append(len(j["nodes"]) - 1)
    # inverse bind matrices: the old ones and two more (minus each finger joint's world position)
    acc = j["accessors"][skin["inverseBindMatrices"]]
    view = j["bufferViews"][acc["bufferView"]]
    ibm = bytearray(bin_[view["byteOffset"]:view["byteOffset"] + view["byteLength"]])
    def world(i):
        parent = {c: p for p, n in enumerate(j["nodes"]) for c in n.get("children", [])}
        w = [0.0, 0.0, 0.0]
        while i is not None:
            w = [a + b for a, b in zip(w, j["nodes"][i].get("translation", [0, 0, 0]))]
            i = parent.get(i)
        return w
    for i in skin["joints"][-2:]:
        w = world(i)
        ibm += struct.pack("<16f", 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -w[0], -w[1], -w[2], 1)
    while len(bin_) % 4:
        bin_.append(0)
    j["bufferViews"].append({"buffer": 0, "byteOffset": len(bin_), "byteLength": len(ibm)})
    bin_ += ibm
    j["accessors"].append({"bufferView": len(j["bufferViews"]) - 1, "componentType": 5126,
                           "count": len(skin["joints"]), "type": "MAT4"})
    skin["inverseBindMatrices"] = len(j["accessors"]) - 1
    j["buffers"][0]["byteLength"] = len(bin_) + (-len(bin_) % 4)
    save(conv + "_in.glb", j, bin_)
print("ok")
PY
check "renamed rigs written ($(tail -1 py_rig.txt))" "[ -s mixamo_in.glb ] && [ -s rigify_in.glb ]"
for conv in mixamo rigify; do
  "$chibify" ${conv}_in.glb -o ${conv}_sd.glb --report ${conv}.json --head-ratio 1.8 --quiet 2>err.txt
  rc=$?
  check "$conv rig: exit 0 ($(head -c 300 err.txt))" "[ $rc -eq 0 ] && [ -s ${conv}_sd.glb ]"
done
node "$here/validate_gltf.js" "$validator" mixamo_sd.glb rigify_sd.glb >validator_rig.txt 2>&1
rc=$?
cat validator_rig.txt
check "validator: 0 errors and 0 warnings on the SD rigs" "[ $rc -eq 0 ] && [ \$(grep -c ' 0 errors, 0 warnings' validator_rig.txt) -eq 2 ]"
python3 - <<'PY' >py_rig.txt 2>&1
import json, struct
def load(path):
    b = open(path, "rb").read()
    jlen = struct.unpack("<I", b[12:16])[0]
    return json.loads(b[20:20 + jlen])
def tree(j):  # joint name -> (parent name, world position)
    parent = {c: p for p, n in enumerate(j["nodes"]) for c in n.get("children", [])}
    out = {}
    for i in j["skins"][0]["joints"]:
        w, k = [0.0, 0.0, 0.0], i
        while k is not None:
            w = [a + b for a, b in zip(w, j["nodes"][k].get("translation", [0, 0, 0]))]
            k = parent.get(k)
        p = parent.get(i)
        out[j["nodes"][i]["name"]] = (j["nodes"][p]["name"] if p is not None and p in j["skins"][0]["joints"] else None, w)
    return out
sub = lambda a, b: [x - y for x, y in zip(a, b)]
norm = lambda a: sum(x * x for x in a) ** 0.5
for conv, fore, hand, f1, f2, expect in (
        ("mixamo", "mixamorig:LeftForeArm", "mixamorig:LeftHand", "mixamorig:LeftHandIndex1", "mixamorig:LeftHandIndex2",
         {"elbow_l": "mixamorig:LeftForeArm", "neck": "mixamorig:Head", "head": "mixamorig:HeadTop_End", "pelvis": "mixamorig:Hips"}),
        ("rigify", "DEF-forearm.L", "DEF-hand.L", "DEF-f_index.01.L", "DEF-f_index.02.L",
         {"elbow_l": "DEF-forearm.L", "neck": "DEF-spine.006", "head": "", "chest": "DEF-spine.003"})):
    r = json.load(open(conv + ".json"))
    assert r["skeleton_source"] == "gltf_skin" and "embed" not in r["timings_ms"], (conv, r["skeleton_source"], r["timings_ms"])
    assert r["rig_convention"] == conv, r["rig_convention"]
    for t, n in expect.items():
        assert r["rig_mapping"][t] == n, (conv, t, r["rig_mapping"][t], n)
    a, b = tree(load(conv + "_in.glb")), tree(load(conv + "_sd.glb"))
    assert {k: v[0] for k, v in a.items()} == {k: v[0] for k, v in b.items()}, (conv, "names or hierarchy differ")
    # the finger follows the forearm: the similarity taking the input's forearm to the output's
    # (here a scale and a turn about the axis across both) predicts the finger joints
    e0, w0, e1, w1 = a[fore][1], a[hand][1], b[fore][1], b[hand][1]
    u, v = sub(w0, e0), sub(w1, e1)
    s = norm(v) / norm(u)
    def rot(x):  # the rotation taking u to v (Rodrigues), applied to x
        import math
        un, vn = [c / norm(u) for c in u], [c / norm(v) for c in v]
        k = [un[1] * vn[2] - un[2] * vn[1], un[2] * vn[0] - un[0] * vn[2], un[0] * vn[1] - un[1] * vn[0]]
        sn, cs = norm(k), sum(p * q for p, q in zip(un, vn))
        if sn < 1e-12:
            return x
        k = [c / sn for c in k]
        kx = [k[1] * x[2] - k[2] * x[1], k[2] * x[0] - k[0] * x[2], k[0] * x[1] - k[1] * x[0]]
        kd = sum(p * q for p, q in zip(k, x))
        return [x[i] * cs + kx[i] * sn + k[i] * kd * (1 - cs) for i in range(3)]
    for f in (f1, f2):
        pred = [e1[i] + s * rot(sub(a[f][1], e0))[i] for i in range(3)]
        err = norm(sub(pred, b[f][1]))
        assert err < 1e-4, (conv, f, "is not where the forearm carries it", pred, b[f][1])
    assert abs(s - 1) > 1e-3 or norm(sub(e1, e0)) > 1e-3, (conv, "the forearm did not change; the test shows nothing")
print("ok")
PY
rc=$?
check "skinned input: skin used, names mapped, hierarchy kept, the finger follows ($(tail -1 py_rig.txt))" "[ $rc -eq 0 ]"

# 2d. animations (tests/cli/gltf_anim.py, independent of chibi): chibi's SD human renamed to Mixamo
# names, rest rotations on six joints, and a clip (shoulder and elbow rotations LINEAR, the other
# elbow CUBICSPLINE, a knee STEP, the hips' translation), fed back at 1.8 heads: the output keeps the
# rest rotations and the five channels; posed by each file's own clip and skin at the keys and
# between them, the SD limbs point where the input's do (< 2 degrees joint to joint, < 5 for the
# skinned forearm's vertices), and the hips' move is the input's times the leg scale (SD legs over
# the input's); the validator passes; three.js's AnimationMixer plays both the same way
python3 "$here/gltf_anim.py" make human.glb anim_in.glb >py_anim.txt 2>&1
"$chibify" anim_in.glb -o anim_sd.glb --head-ratio 1.8 --quiet 2>err.txt
rc=$?
check "animated rig: exit 0 ($(head -c 300 err.txt; tail -1 py_anim.txt))" "[ $rc -eq 0 ] && [ -s anim_sd.glb ]"
python3 "$here/gltf_anim.py" check anim_in.glb anim_sd.glb >py_anim.txt 2>&1
rc=$?
check "animated rig: the clip plays on the SD character ($(tail -1 py_anim.txt))" "[ $rc -eq 0 ]"
tail -1 py_anim.txt
node "$here/validate_gltf.js" "$validator" anim_sd.glb >validator_anim.txt 2>&1
rc=$?
cat validator_anim.txt
check "validator: 0 errors and 0 warnings on the animated SD rig" "[ $rc -eq 0 ] && grep -q ' 0 errors, 0 warnings' validator_anim.txt"
# and played by three.js's own AnimationMixer (tests/cli/play_three.mjs): the same limbs, the same hips
node "$here/play_three.mjs" "$three" anim_in.glb anim_sd.glb >three_anim.txt 2>&1
rc=$?
cat three_anim.txt
check "three.js AnimationMixer: the clip plays on the SD character ($(tail -1 three_anim.txt))" "[ $rc -eq 0 ]"

# 2e. what a skinned input passes through (tests/cli/gltf_pass.py, independent of chibi): the Mixamo
# rig above with UVs, two materials (base colour, metallic-roughness and occlusion in one image, a
# normal map with its own sampler and scale, an emissive map with KHR_texture_transform, emissive
# strength; the other unlit and with an extension chibi cannot carry) and extras everywhere (nested,
# unicode escapes, integers beyond 2^53), an extension on a joint; once with one skin, once with the
# cloth on a mesh of its own skinned by a second skin (the joints in reverse order): both outputs
# keep every extras value (compared by Python's json), each texture's image bytes, scale and
# sampler, the extensions the output satisfies (declared), have one skin and TANGENT; the two-skin
# output is the one-skin output; the dropped extensions are named in the report; the validator
# passes on both
python3 "$here/gltf_pass.py" make mixamo_in.glb pass_in.glb >py_pass.txt 2>&1 &&
  python3 "$here/gltf_pass.py" make mixamo_in.glb pass2_in.glb --two-skins >>py_pass.txt 2>&1
check "pass-through inputs written ($(tail -1 py_pass.txt))" "[ -s pass_in.glb ] && [ -s pass2_in.glb ]"
for f in pass pass2; do
  "$chibify" ${f}_in.glb -o ${f}_sd.glb --report ${f}.json --head-ratio 1.8 --quiet 2>err.txt
  rc=$?
  check "$f: exit 0 ($(head -c 300 err.txt))" "[ $rc -eq 0 ] && [ -s ${f}_sd.glb ]"
  check "$f: the skin is used" "grep -q '\"skeleton_source\": \"gltf_skin\"' ${f}.json"
  check "$f: the extensions left out are named" \
    "grep -q \"'VRMC_node_constraint' is left out\" ${f}.json && grep -q \"'EXT_made_up_shading' is left out\" ${f}.json"
done
python3 "$here/gltf_pass.py" check pass_in.glb pass_sd.glb >py_pass.txt 2>&1
rc=$?
check "one skin: extras, textures and extensions passed through ($(tail -1 py_pass.txt))" "[ $rc -eq 0 ]"
python3 "$here/gltf_pass.py" check pass2_in.glb pass2_sd.glb pass_sd.glb >py_pass.txt 2>&1
rc=$?
check "two skins merged: the same, and one skin's result ($(tail -1 py_pass.txt))" "[ $rc -eq 0 ]"
node "$here/validate_gltf.js" "$validator" pass_sd.glb pass2_sd.glb >validator_pass.txt 2>&1
rc=$?
cat validator_pass.txt
check "validator: 0 errors and 0 warnings on the pass-through outputs" \
  "[ $rc -eq 0 ] && [ \$(grep -c ' 0 errors, 0 warnings' validator_pass.txt) -eq 2 ]"

# 3. the container: header, chunks, alignment; what the JSON holds
python3 - "$have_meshes" "${files[@]}" <<'PY' >py.txt 2>&1
import base64, json, struct, sys
have_meshes = sys.argv[1] == "1"
def load(path):
    b = open(path, "rb").read()
    if path.endswith(".gltf"):
        j = json.loads(b)
        uri = j["buffers"][0]["uri"]
        assert uri.startswith("data:application/octet-stream;base64,"), uri[:40]
        return j, base64.b64decode(uri.split(",", 1)[1])
    magic, version, length = struct.unpack("<4sII", b[:12])
    assert magic == b"glTF" and version == 2 and length == len(b), (path, magic, version, length, len(b))
    jlen, jtype = struct.unpack("<II", b[12:20])
    assert jtype == 0x4E4F534A and jlen % 4 == 0, (path, "JSON chunk")
    blen, btype = struct.unpack("<II", b[20 + jlen:28 + jlen])
    assert btype == 0x004E4942 and blen % 4 == 0 and 28 + jlen + blen == len(b), (path, "BIN chunk")
    return json.loads(b[20:20 + jlen]), b[28 + jlen:]
out = {}
for path in sys.argv[2:]:
    j, bin_ = load(path)
    out[path] = j
    assert j["buffers"][0]["byteLength"] == len(bin_), path
    for v in j["bufferViews"]:
        assert v["byteOffset"] % 4 == 0, (path, v)
    prim = j["meshes"][0]["primitives"][0]
    assert {"POSITION", "NORMAL", "JOINTS_0", "WEIGHTS_0"} <= set(prim["attributes"]), (path, prim)
    names = [n.get("name") for n in j["nodes"]]
    assert "elbow_l" in names or "knee_l" in names, (path, names)
    skin = j["skins"][0]
    assert len(skin["joints"]) == len(j["nodes"]) - 1, path
    # no reference to anything outside the file
    for key in ("images", "buffers"):
        for x in j.get(key, []):
            assert "uri" not in x or x["uri"].startswith("data:"), (path, x)
    # weights: 4 per vertex, summing to 1; unused slots joint 0
    acc = j["accessors"][prim["attributes"]["WEIGHTS_0"]]
    view = j["bufferViews"][acc["bufferView"]]
    w = struct.unpack("<%df" % (4 * acc["count"]), bin_[view["byteOffset"]:view["byteOffset"] + view["byteLength"]])
    jacc = j["accessors"][prim["attributes"]["JOINTS_0"]]
    jview = j["bufferViews"][jacc["bufferView"]]
    js = bin_[jview["byteOffset"]:jview["byteOffset"] + jview["byteLength"]]
    for i in range(acc["count"]):
        q = w[4 * i:4 * i + 4]
        assert abs(sum(q) - 1) < 1e-6 and min(q) >= 0, (path, i, q)
        for k in range(4):
            assert q[k] > 0 or js[4 * i + k] == 0, (path, i, k, "unused slot not joint 0")
def box(j):
    a = j["accessors"][j["meshes"][0]["primitives"][0]["attributes"]["POSITION"]]
    return a["min"], a["max"]
def joint(j, name):  # a joint node's world position (the nodes are translations only)
    parent = {c: i for i, n in enumerate(j["nodes"]) for c in n.get("children", [])}
    k, p = [n.get("name") for n in j["nodes"]].index(name), [0.0, 0.0, 0.0]
    while k is not None:
        p = [a + b for a, b in zip(p, j["nodes"][k].get("translation", [0, 0, 0]))]
        k = parent.get(k)
    return p
# +Y up: the humans' heads are above their ankles along +Y, their largest offset (the SD human in
# its T-pose is wider than it is tall, so the box does not tell)
for p in ["human.glb"] + (["homer.glb", "homer_z.glb"] if have_meshes else []):
    d = [a - b for a, b in zip(joint(out[p], "head"), joint(out[p], "ankle_l"))]
    assert d[1] > 0 and d[1] == max(map(abs, d)), (p, "not +Y up", d)
if have_meshes:
    # homer given Z up comes out as homer given Y up (same frame, same result up to the solver)
    (lo, hi), (lz, hz) = box(out["homer.glb"]), box(out["homer_z.glb"])
    h = hi[1] - lo[1]
    assert all(abs(a - b) < 0.01 * h for a, b in zip(lo + hi, lz + hz)), (lo, hi, lz, hz)
    assert "TEXCOORD_0" in out["spot.gltf"]["meshes"][0]["primitives"][0]["attributes"]
    assert "TEXCOORD_0" not in out["homer.glb"]["meshes"][0]["primitives"][0]["attributes"]
    # the input's materials carried from glTF input
    for p in ("homer_from_glb.glb", "spot_from_gltf.glb"):
        assert [m["name"] for m in out[p]["materials"]] == ["red", "blue"], out[p].get("materials")
        assert len(out[p]["meshes"][0]["primitives"]) == 2, p
    assert "TEXCOORD_0" in out["spot_from_gltf.glb"]["meshes"][0]["primitives"][0]["attributes"]
    if "frankie.glb" in out:
        f = out["frankie.glb"]
        assert [m["name"] for m in f["materials"]] == ["skin", "tail"], f["materials"]
        assert sorted(i["mimeType"] for i in f["images"]) == ["image/jpeg", "image/png"], f["images"]
        assert len(f["meshes"][0]["primitives"]) == 2
        assert all("baseColorTexture" in m["pbrMetallicRoughness"] for m in f["materials"])
print("ok")
PY
rc=$?  # (read before the check's arguments run tail)
check "container layout and content ($(tail -1 py.txt))" "[ $rc -eq 0 ]"

# 4. the Khronos validator: 0 errors, 0 warnings on every file
node "$here/validate_gltf.js" "$validator" "${files[@]}" >validator.txt 2>&1
rc=$?
cat validator.txt
check "validator: 0 errors and 0 warnings on every file" "[ $rc -eq 0 ] && [ \$(grep -c ' 0 errors, 0 warnings' validator.txt) -eq ${#files[@]} ]"

# 5. three.js's GLTFLoader: SkinnedMeshes with one bone per joint (the skeleton file's count) and
# the report's vertex and triangle counts (the samples have no UVs, so no vertex is split), the rest
# pose, textures (checked bytes, no DOM in node), elbow_l turned through three.js's skinning
three_files=(human.glb:human_sd.skel:human.json quadruped.glb:quadruped_sd.skel:quadruped.json)
for f in "${files[@]}"; do
  case $f in human.glb | quadruped.glb) ;; *) three_files+=("$f") ;; esac
done
node "$here/load_three.mjs" "$three" "${three_files[@]}" >three.txt 2>&1
rc=$?
cat three.txt
check "three.js: every file loads as skinned meshes and poses" "[ $rc -eq 0 ] && [ \$(grep -c ': ok: ' three.txt) -eq ${#files[@]} ]"

# 6. the error contract: nothing written on failure, an output never overwrites an input
"$chibify" --sample human -o bad.glb --skeleton missing.skel --quiet 2>err.txt
rc=$?
check "a failed run writes no .glb (exit $rc)" "[ $rc -eq 2 ] && [ ! -e bad.glb ]"
cp human.glb in.glb
"$chibify" in.glb -o in.glb --quiet 2>err.txt
rc=$?
check "the input is never overwritten ($(head -c 200 err.txt))" "[ $rc -eq 2 ] && cmp -s in.glb human.glb"
"$chibify" --sample human -o out.gltb --quiet 2>err.txt
rc=$?
check "an unknown extension is refused, naming glTF ($(head -c 200 err.txt))" "[ $rc -eq 2 ] && [ ! -e out.gltb ] && grep -q '.glb or .gltf' err.txt"

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
