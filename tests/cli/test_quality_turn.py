#!/usr/bin/env python3
"""chibi-quality --turn: a quarter turn about up turns the voxel grid with the character, so the
knight's measures (head, ratio, flips, embedding against its turned head truth) must agree with
the unturned ones, within 1% (or 0.002: a face flipped more or less; cos 90 degrees is not 0 in
floating point, so the turned mesh is not an exact permutation); a truth or a front left unturned
would put the neck far off its plane and change the torso's aspect. Exit 77 (skip) without the
shared meshes."""
import json, os, subprocess, sys, tempfile

exe, meshes = sys.argv[1], sys.argv[2]
if not os.path.exists(os.path.join(meshes, "heads.json")):
    print("skipped: %s/heads.json not found (the ../shared/data/meshes folder is absent)" % meshes)
    sys.exit(77)
rows = []
with tempfile.TemporaryDirectory() as d:
    for turn in ("0", "90", "-90"):
        out = os.path.join(d, "q%s.json" % turn)
        subprocess.run([exe, "--meshes", meshes, "--only", "decimated-knight", "--no-resolution",
                        "--turn", turn, "--json", out], check=True, stdout=subprocess.DEVNULL)
        rows.append(json.load(open(out))[0])
def flat(x, key=""):
    if isinstance(x, dict):
        for k, v in x.items(): yield from flat(v, key + "/" + k)
    elif isinstance(x, list):
        for i, v in enumerate(x): yield from flat(v, key + "/%d" % i)
    elif isinstance(x, (int, float)) and not isinstance(x, bool):
        yield key, float(x)
base = dict(flat(rows[0]))
assert "embedding" in rows[0] and base["/embedding/neck_to_plane"] < 0.05, rows[0]
bad = 0
for turned in rows[1:]:
    for k, v in flat(turned):
        if abs(v - base[k]) > max(0.01 * abs(base[k]), 0.002):
            print("%s: %g turned, %g not" % (k, v, base[k]))
            bad += 1
print("quality_turn: %d measures compared, %d differ" % (2 * len(base), bad))
sys.exit(1 if bad else 0)
