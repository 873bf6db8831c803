#!/usr/bin/env bash
# Fuzzes with libFuzzer + ASan + UBSan for SECONDS (default 300). Needs Debian's clang (apt-get
# install clang). Crashing inputs are left as crash-* in build-fuzz/; a run prints libFuzzer's
# summary.
#   tools/fuzz.sh [read] [SECONDS]     the file readers (OBJ, OFF, PLY, STL, glTF meshes; chibi and TGF skeletons),
#                                      glTF written back from what was read, JSON parse -> write -> parse
#   tools/fuzz.sh pipeline [SECONDS]   the stages after them: check, embed, heat weights, stylize, write
#                                      (tools/fuzz/fuzz_pipeline.cpp), from tools/fuzz/corpus_pipeline/;
#                                      new inputs go to build-fuzz/corpus_pipeline/
# Extra arguments after SECONDS go to libFuzzer (e.g. -jobs=2 -workers=2).
set -euo pipefail
cd "$(dirname "$0")/.."
target=read
if [ $# -gt 0 ] && [[ ! $1 =~ ^[0-9]+$ ]]; then target=$1; shift; fi
secs=${1:-300}
[ $# -gt 0 ] && shift
mkdir -p build-fuzz
eigen=$(pkg-config --cflags eigen3 2>/dev/null || echo -I/usr/include/eigen3)
flags="-std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -Iinclude $eigen"
case $target in
  read)
    mkdir -p build-fuzz/corpus
    clang++ $flags tools/fuzz/fuzz_read.cpp -o build-fuzz/fuzz_read
    # seeds: one small valid file per format (the first byte picks the reader)
    printf '\000v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1\n' >build-fuzz/corpus/obj
    printf '\001OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n' >build-fuzz/corpus/off
    printf '\002ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n' >build-fuzz/corpus/ply
    printf '\003solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n' >build-fuzz/corpus/stl
    printf '\004template human\njoint pelvis 0 1 0 - -\njoint spine 0 1.2 0 pelvis spine\n' >build-fuzz/corpus/skel
    printf '\0051 0 1 0\n2 0 1.2 0\n#\n1 2\n' >build-fuzz/corpus/tgf
    printf '\007{"a":[1,2.5e-3,-0,1E-400,"\\u00e9\\ud83d\\ude00\\n"],"b":{"c":null,"d":true},"big":12345678901234567890}' >build-fuzz/corpus/json
    # glTF: a .gltf with a data URI (one triangle, u16 indices, a material) and the same as .glb
    python3 - build-fuzz/corpus <<'PY'
import base64, json, struct, sys
bin_ = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0) + struct.pack("<3H2x", 0, 1, 2) + struct.pack("<6f", 0, 0, 1, 0, 0, 1)
doc = {"asset": {"version": "2.0", "extras": {"a": [1, {"b": "\u00e9"}], "big": 12345678901234567890}}, "scene": 0, "scenes": [{"nodes": [0]}],
       "nodes": [{"children": [1], "translation": [1, 0, 0]}, {"mesh": 0, "rotation": [0, 0, 0.6, 0.8], "scale": [2, 2, 2]}],
       "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 2}, "indices": 1, "material": 0}]}],
       "materials": [{"name": "m", "pbrMetallicRoughness": {"baseColorFactor": [1, 0, 0, 1]}, "extras": [1, 2],
                      "extensions": {"KHR_materials_unlit": {}, "KHR_materials_emissive_strength": {"emissiveStrength": 2}}}],
       "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
                     {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"},
                     {"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC2"}],
       "bufferViews": [{"buffer": 0, "byteLength": 36, "byteStride": 12}, {"buffer": 0, "byteOffset": 36, "byteLength": 6},
                       {"buffer": 0, "byteOffset": 44, "byteLength": 24}],
       "buffers": [{"byteLength": len(bin_)}]}
glb_json = json.dumps(doc, separators=(",", ":")).encode()
glb_json += b" " * (-len(glb_json) % 4)
glb = b"glTF" + struct.pack("<II", 2, 28 + len(glb_json) + len(bin_)) + struct.pack("<I4s", len(glb_json), b"JSON") + glb_json
glb += struct.pack("<I4s", len(bin_), b"BIN\0") + bin_
doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(bin_).decode()
open(sys.argv[1] + "/gltf", "wb").write(b"\x06" + json.dumps(doc).encode())
open(sys.argv[1] + "/glb", "wb").write(b"\x06" + glb)
# skinned: the human template's 17 joints with Mixamo names (translations from their parents),
# the triangle's vertices on three of them
J = [("Hips", None, (0, .5, 0)), ("Spine", 0, (0, .62, 0)), ("Spine2", 1, (0, .74, 0)), ("Head", 2, (0, .84, 0)),
     ("HeadTop_End", 3, (0, 1, 0))]
for side, x in (("Left", 1), ("Right", -1)):
    J += [(side + "Arm", 2, (.17 * x, .77, 0)), (side + "ForeArm", len(J), (.4 * x, .77, 0)),
          (side + "Hand", len(J) + 1, (.62 * x, .77, 0))]
for side, x in (("Left", 1), ("Right", -1)):
    J += [(side + "UpLeg", 0, (.09 * x, .5, 0)), (side + "Leg", len(J), (.09 * x, .27, .01)),
          (side + "Foot", len(J) + 1, (.09 * x, .05, 0))]
skin_bin = bin_ + struct.pack("<12B", 0, 0, 0, 0, 3, 0, 0, 0, 9, 0, 0, 0) + struct.pack("<12f", *([1, 0, 0, 0] * 3))
for name, parent, p in J:
    skin_bin += struct.pack("<16f", 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -p[0], -p[1], -p[2], 1)
nodes = [{"mesh": 0, "skin": 0}]
for k, (name, parent, p) in enumerate(J):
    q = J[parent][2] if parent is not None else (0, 0, 0)
    nodes.append({"name": "mixamorig:" + name, "translation": [a - b for a, b in zip(p, q)]})
    if parent is not None:
        nodes[1 + parent].setdefault("children", []).append(1 + k)
sk = {"asset": {"version": "2.0"}, "scenes": [{"nodes": [0, 1]}], "nodes": nodes, "skins": [{"joints": list(range(1, 18)), "inverseBindMatrices": 5}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "JOINTS_0": 3, "WEIGHTS_0": 4}, "indices": 1}]}],
      "accessors": doc["accessors"][:3] + [{"bufferView": 3, "componentType": 5121, "count": 3, "type": "VEC4"},
                                           {"bufferView": 4, "componentType": 5126, "count": 3, "type": "VEC4"},
                                           {"bufferView": 5, "componentType": 5126, "count": 17, "type": "MAT4"}],
      "bufferViews": doc["bufferViews"] + [{"buffer": 0, "byteOffset": 68, "byteLength": 12}, {"buffer": 0, "byteOffset": 80, "byteLength": 48},
                                           {"buffer": 0, "byteOffset": 128, "byteLength": 17 * 64}],
      "buffers": [{"byteLength": len(skin_bin), "uri": "data:application/octet-stream;base64," + base64.b64encode(skin_bin).decode()}]}
open(sys.argv[1] + "/gltf_skin", "wb").write(b"\x06" + json.dumps(sk, separators=(",", ":")).encode())
PY
    cd build-fuzz
    ./fuzz_read -max_total_time="$secs" -max_len=4096 -rss_limit_mb=2048 -timeout=10 "$@" corpus 2>&1 | tail -3
    ;;
  pipeline)
    mkdir -p build-fuzz/corpus_pipeline
    # -O2: a sample input takes 10.6 s at -O1, 8.5 s at -O2 under the sanitizers (0.3 s in Release);
    # -timeout=120 as a loaded machine made one take more than 30 s
    clang++ ${flags/-O1/-O2} tools/fuzz/fuzz_pipeline.cpp -o build-fuzz/fuzz_pipeline
    cd build-fuzz
    # new inputs into build-fuzz/corpus_pipeline, seeds read from the checked-in corpus
    ./fuzz_pipeline -max_total_time="$secs" -max_len=1024 -rss_limit_mb=2048 -timeout=120 -print_final_stats=1 "$@" \
      corpus_pipeline ../tools/fuzz/corpus_pipeline 2>&1 | grep -E '^(#|stat::|==|SUMMARY|Done)|ERROR|Test unit' | tail -15
    ;;
  *)
    echo "usage: tools/fuzz.sh [read|pipeline] [SECONDS] [libFuzzer flags]" >&2
    exit 2
    ;;
esac
