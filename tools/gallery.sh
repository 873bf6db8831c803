#!/usr/bin/env bash
# Makes the README gallery (docs/gallery/*.png) with chibify from the built-in samples.
# usage: bash tools/gallery.sh [path/to/chibify]      (default: build/examples/chibify/chibify)
set -euo pipefail
cd "$(dirname "$0")/.."
chibify=${1:-build/examples/chibify/chibify}
out=docs/gallery
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$out"
size=560x280
# head ratios, like Fig. 10 of the paper
for r in 4 3 2.5 2; do
  "$chibify" --sample human -o "$tmp/h.obj" --head-ratio $r --preview "$out/human_$r.png" --preview-size $size --quiet
done
for r in 3.5 2.5; do
  "$chibify" --sample quadruped -o "$tmp/q.obj" --head-ratio $r --preview "$out/quadruped_$r.png" --preview-size $size --quiet
done
# skeletons drawn over the meshes
"$chibify" --sample human -o "$tmp/h.obj" --head-ratio 2.5 --preview "$out/human_skeleton.png" --preview-size $size \
  --preview-skeleton --quiet
# bone weights of the left upper arm
"$chibify" --sample human -o "$tmp/h.obj" --head-ratio 2.5 --preview "$out/human_weights_elbow_l.png" --preview-size $size \
  --preview-weights elbow_l --quiet
# emphasis along a bone (like Fig. 12): stretch the quadruped's neck by S = 3
"$chibify" --sample quadruped -o "$tmp/q.obj" --head-ratio 2.5 --save-input "$tmp/q_in.obj" --save-skeleton "$tmp/q.skel" --quiet
python3 - "$tmp/q_in.obj" "$tmp/q.skel" "$tmp/neck.txt" <<'PY'
import sys
V = [tuple(map(float, l.split()[1:4])) for l in open(sys.argv[1]) if l.startswith("v ")]
J = {}
for l in open(sys.argv[2]):
    t = l.split()
    if t and t[0] == "joint":
        J[t[1]] = tuple(map(float, t[2:5]))
a, b = J["chest"], J["neck"]
def dist(p):  # distance from p to the segment a-b, and its parameter
    d = [b[k] - a[k] for k in range(3)]
    t = sum((p[k] - a[k]) * d[k] for k in range(3)) / sum(x * x for x in d)
    t = max(0.0, min(1.0, t))
    q = [a[k] + t * d[k] for k in range(3)]
    return sum((p[k] - q[k]) ** 2 for k in range(3)) ** 0.5, t
L = sum((b[k] - a[k]) ** 2 for k in range(3)) ** 0.5
with open(sys.argv[3], "w") as f:
    for i, p in enumerate(V):
        d, t = dist(p)
        if 0.25 < t < 0.9 and d < 0.6 * L:
            f.write(f"{i}\n")
PY
"$chibify" --sample quadruped -o "$tmp/q.obj" --head-ratio 2.5 --stretch "$tmp/neck.txt:3" \
  --preview "$out/quadruped_neck_stretch.png" --preview-size $size --quiet
ls -l "$out"
du -ch "$out"/*.png | tail -1
