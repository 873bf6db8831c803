"""Writes an OBJ as a static glTF 2.0 file, independently of chibi (Python standard library only),
for the tests of chibify's glTF input.

usage: obj_to_gltf.py IN.obj OUT.glb|OUT.gltf [--uv] [--external]
- the vertices in OBJ order (a vertex per (v, vt) pair with --uv, as a glTF needs), u32 indices;
- the faces in two primitives (first half, second half) with two materials, the mesh on a child
  node of an identity root node;
- .glb: one binary chunk; .gltf: the buffer as a data URI, or with --external a .bin beside it.
"""
import base64
import json
import os
import struct
import sys

src, dst = sys.argv[1], sys.argv[2]
with_uv, external = "--uv" in sys.argv, "--external" in sys.argv
v, vt, faces = [], [], []
for line in open(src):
    t = line.split()
    if not t:
        continue
    if t[0] == "v":
        v.append(tuple(float(x) for x in t[1:4]))
    elif t[0] == "vt":
        vt.append((float(t[1]), float(t[2]) if len(t) > 2 else 0.0))
    elif t[0] == "f":
        corners = []
        for c in t[1:]:
            p = c.split("/")
            vi = int(p[0])
            ti = int(p[1]) if len(p) > 1 and p[1] else 0
            corners.append((vi - 1 if vi > 0 else len(v) + vi, (ti - 1 if ti > 0 else len(vt) + ti) if ti else -1))
        for k in range(1, len(corners) - 1):
            faces.append((corners[0], corners[k], corners[k + 1]))
if with_uv:
    key, positions, uvs = {}, [], []
    def vertex(c):
        if c not in key:
            key[c] = len(positions)
            positions.append(v[c[0]])
            uvs.append(vt[c[1]] if c[1] >= 0 else (0.0, 0.0))
        return key[c]
    tris = [tuple(vertex(c) for c in f) for f in faces]
else:
    positions, uvs = v, []
    tris = [tuple(c[0] for c in f) for f in faces]

bin_ = bytearray()
views, accessors = [], []
def add(data, count, ctype, type_, target, extra=None):
    while len(bin_) % 4:
        bin_.append(0)
    views.append({"buffer": 0, "byteOffset": len(bin_), "byteLength": len(data), "target": target})
    bin_.extend(data)
    a = {"bufferView": len(views) - 1, "componentType": ctype, "count": count, "type": type_}
    a.update(extra or {})
    accessors.append(a)
    return len(accessors) - 1
lo = [min(p[k] for p in positions) for k in range(3)]
hi = [max(p[k] for p in positions) for k in range(3)]
# min/max as the float32 values stored
f32 = lambda x: struct.unpack("<f", struct.pack("<f", x))[0]
pos = add(b"".join(struct.pack("<3f", *p) for p in positions), len(positions), 5126, "VEC3", 34962,
          {"min": [f32(x) for x in lo], "max": [f32(x) for x in hi]})
attributes = {"POSITION": pos}
if with_uv:
    attributes["TEXCOORD_0"] = add(b"".join(struct.pack("<2f", u, 1 - w) for u, w in uvs), len(uvs), 5126, "VEC2", 34962)
half = len(tris) // 2
prims = []
for m, part in enumerate((tris[:half], tris[half:])):
    idx = add(b"".join(struct.pack("<3I", *t) for t in part), 3 * len(part), 5125, "SCALAR", 34963)
    prims.append({"attributes": attributes, "indices": idx, "material": m, "mode": 4})
doc = {"asset": {"version": "2.0", "generator": "obj_to_gltf.py"}, "scene": 0, "scenes": [{"nodes": [0]}],
       "nodes": [{"name": "root", "children": [1]}, {"name": "body", "mesh": 0}],
       "meshes": [{"primitives": prims}],
       "materials": [{"name": "red", "pbrMetallicRoughness": {"baseColorFactor": [1, 0, 0, 1], "metallicFactor": 0}},
                     {"name": "blue", "pbrMetallicRoughness": {"baseColorFactor": [0, 0, 1, 1], "metallicFactor": 0}}],
       "accessors": accessors, "bufferViews": views, "buffers": [{"byteLength": len(bin_)}]}
while len(bin_) % 4:
    bin_.append(0)
if dst.endswith(".gltf"):
    if external:
        name = os.path.splitext(os.path.basename(dst))[0] + ".bin"
        open(os.path.join(os.path.dirname(dst) or ".", name), "wb").write(bin_)
        doc["buffers"][0]["uri"] = name
    else:
        doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(bytes(bin_)).decode()
    open(dst, "w").write(json.dumps(doc))
else:
    j = json.dumps(doc, separators=(",", ":")).encode()
    j += b" " * (-len(j) % 4)
    out = b"glTF" + struct.pack("<II", 2, 28 + len(j) + len(bin_)) + struct.pack("<I", len(j)) + b"JSON" + j
    out += struct.pack("<I", len(bin_)) + b"BIN\0" + bytes(bin_)
    open(dst, "wb").write(out)
