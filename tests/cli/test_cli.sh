#!/usr/bin/env bash
# End-to-end tests of chibify: outputs, the JSON report, and the error contract (one line on
# stderr, exit code 2, no output written, input untouched).
# usage: test_cli.sh CHIBIFY MESHES_DIR WORK_DIR
set -u
chibify=$1 meshes=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAILED: $*"; }
check() { if eval "$2"; then ok; else bad "$1"; fi; }

# expects exit code 2, exactly one line on stderr containing $2, and no file $3
expect_error() {
  local name=$1 needle=$2 nofile=$3; shift 3
  "$@" >out.txt 2>err.txt
  local rc=$?
  check "$name: exit code 2 (got $rc)" "[ $rc -eq 2 ]"
  check "$name: one line on stderr" "[ \$(wc -l <err.txt) -eq 1 ]"
  check "$name: message mentions '$needle' ($(head -c 300 err.txt))" "grep -q -- \"$needle\" err.txt"
  [ -n "$nofile" ] && check "$name: no output file" "[ ! -e \"$nofile\" ]"
}

# 1. the built-in samples
for s in human quadruped; do
  "$chibify" --sample $s -o $s.obj --head-ratio 2.5 --report $s.json --preview $s.png \
    --save-skeleton $s.skel --save-deformed-skeleton ${s}_sd.skel --quiet 2>err.txt
  rc=$?
  check "sample $s: exit 0 ($(head -c 300 err.txt))" "[ $rc -eq 0 ]"
  check "sample $s: OBJ written" "[ -s $s.obj ] && grep -q '^v ' $s.obj && grep -q '^f ' $s.obj"
  check "sample $s: PNG written" "[ \"\$(head -c 8 $s.png | od -An -tx1 | tr -d ' \n')\" = 89504e470d0a1a0a ]"
  check "sample $s: skeletons written" "grep -q '^joint head ' $s.skel && grep -q '^joint head ' ${s}_sd.skel"
  check "sample $s: quiet means no stderr" "[ ! -s err.txt ]"
  check "sample $s: no temporary files left" "[ -z \"\$(ls | grep chibi-tmp)\" ]"
  python3 - "$s.json" "$s.obj" <<'PY' >py.txt 2>&1
import json, math, sys
r = json.load(open(sys.argv[1]))
for k in ["vertices", "faces", "timings_ms", "proportions", "warnings"]:
    assert k in r, k
for k in ["load", "weights", "assemble", "solve", "write", "total"]:
    assert k in r["timings_ms"] and r["timings_ms"][k] >= 0, k
a = r["proportions"]["achieved"]["head_ratio"]
assert abs(a - 2.5) < 1e-6, a
assert abs(r["proportions"]["requested"]["head_ratio"] - 2.5) < 1e-12
t = r["skeleton_trust"]
assert t["trusted"] is True and t["findings"] == [], t
assert [m["check"] for m in t["measurements"]] == ["head_ratio", "head_extent"] + ["limb_extent"] * 4 + ["head_area"], t
assert all(m["passed"] and m["low"] <= m["value"] <= m["high"] for m in t["measurements"]), t
v = [l for l in open(sys.argv[2]) if l.startswith("v ")]
assert len(v) == r["vertices"], (len(v), r["vertices"])
for l in v:
    assert all(math.isfinite(float(x)) for x in l.split()[1:4]), l
PY
  rc=$?
  check "sample $s: report consistent ($(tail -1 py.txt))" "[ $rc -eq 0 ]"
done
# the proportions' defaults and 'keep': a human's delta_BH is at most 0.65 by default; 'keep' gives
# the input skeleton's delta_BH and rho_BF in the report
"$chibify" --sample human -o keep.obj --report keep.json --shoulder-head-ratio keep --body-leg-ratio keep --quiet
python3 - human.json keep.json <<'PY' >py.txt 2>&1
import json, sys
d, k = (json.load(open(f))["proportions"] for f in sys.argv[1:3])
assert d["input"]["shoulder_head_ratio"] > 1.2, d["input"]
assert d["requested"]["shoulder_head_ratio"] <= 0.65 + 1e-9, d["requested"]
for q in ["shoulder_head_ratio", "body_leg_ratio"]:
    assert abs(k["requested"][q] - k["input"][q]) < 1e-9 * k["input"][q], (q, k)
    assert abs(k["achieved"][q] - k["input"][q]) < 1e-6 * k["input"][q], (q, k)
PY
rc=$?
check "proportions: default delta_BH <= 0.65 for a human, 'keep' keeps the input's ($(tail -1 py.txt))" "[ $rc -eq 0 ]"
expect_error "--shoulder-head-ratio kept" "expects a number" y.obj "$chibify" --sample human -o y.obj --shoulder-head-ratio kept
# rho_H counted on the mesh (default) or in head-bone lengths (--head-ratio-on bones, Eq. 1 as
# printed): the default's output mesh is 2.5 of its heads tall, the paper's is not (its head bone
# is shorter than the head), and both skeletons say 2.5 in their own count
"$chibify" --sample human -o bones.obj --report bones.json --head-ratio-on bones --quiet
python3 - human.json bones.json <<'PY' >py.txt 2>&1
import json, sys
d, b = (json.load(open(f)) for f in sys.argv[1:3])
assert abs(d["mesh"]["head_ratio"] - 2.5) < 0.025, d["mesh"]
assert abs(d["proportions"]["input"]["head_ratio"] - d["mesh"]["input_head_ratio"]) < 1e-9, d
assert abs(b["proportions"]["achieved"]["head_ratio"] - 2.5) < 1e-6, b["proportions"]
assert b["mesh"]["head_ratio"] > 2.6, b["mesh"]
assert b["proportions"]["input"]["head_ratio"] > b["mesh"]["input_head_ratio"] + 0.2, (b["proportions"]["input"], b["mesh"])
print("mesh ratio: default %.3f, bones %.3f" % (d["mesh"]["head_ratio"], b["mesh"]["head_ratio"]))
PY
rc=$?
check "proportions: --head-ratio-on mesh (default) / bones ($(tail -1 py.txt))" "[ $rc -eq 0 ]"
expect_error "--head-ratio-on head" "expects 'mesh' or 'bones'" y.obj "$chibify" --sample human -o y.obj --head-ratio-on head
# the SD human is shorter than the input: compare the heights of the two OBJ files
"$chibify" --sample human -o human_ref.obj --head-ratio 2.5 --weights 1,0,0,0,0 --quiet
python3 - human.obj <<'PY' >py.txt 2>&1
import sys
ys = [float(l.split()[2]) for l in open(sys.argv[1]) if l.startswith("v ")]
h = max(ys) - min(ys)
assert h < 0.75 * 1.8, h   # the sample is 1.8 tall; rho_H 2.5 makes it much shorter
PY
rc=$?
check "sample human: SD version is shorter ($(tail -1 py.txt))" "[ $rc -eq 0 ]"

# 2. a real mesh with its TGF skeleton, other output formats
if [ -f "$meshes/elephant.obj" ]; then
  cp "$meshes/elephant.obj" in.obj && chmod u+w in.obj
  sum=$(md5sum <in.obj)
  "$chibify" in.obj -o el.ply --skeleton "$meshes/elephant.tgf" --head-ratio 3 --quiet
  check "elephant: PLY written" "[ \$? -eq 0 ] && head -1 el.ply | grep -q ply"
  "$chibify" in.obj -o el.obj --skeleton "$meshes/elephant.tgf" --head-ratio 3 --quiet
  check "elephant: OBJ keeps the face lines" "[ \"\$(grep -c '^f ' el.obj)\" = \"\$(grep -c '^f ' in.obj)\" ]"
  check "elephant: input untouched" "[ \"\$(md5sum <in.obj)\" = \"$sum\" ]"
  expect_error "output names input" "is the input" "" "$chibify" in.obj -o in.obj --skeleton "$meshes/elephant.tgf"
  check "output names input: input untouched" "[ \"\$(md5sum <in.obj)\" = \"$sum\" ]"
else
  echo "skipped: $meshes/elephant.obj not found"
fi

# 3. automatic embedding: no --skeleton
if [ -f "$meshes/spot.obj" ]; then
  "$chibify" "$meshes/spot.obj" -o spot_sd.obj --report spot.json --save-skeleton spot.skel \
    --save-deformed-skeleton spot_sd.skel --quiet 2>err.txt
  rc=$?
  check "spot: embedded and stylized ($(head -c 300 err.txt))" "[ $rc -eq 0 ] && [ -s spot_sd.obj ]"
  python3 - spot.json spot.skel spot_sd.skel <<'PY' >py.txt 2>&1
import json, sys
r = json.load(open(sys.argv[1]))
assert r["timings_ms"]["embed"] > 0, r["timings_ms"]
assert r["template"] == "quadruped", r["template"]
def joints(path):
    return {l.split()[1]: [float(x) for x in l.split()[2:5]] for l in open(path) if l.startswith("joint ")}
a, b = joints(sys.argv[2]), joints(sys.argv[3])
assert set(a) == set(b) and {"head", "tail", "forefoot_l", "hindfoot_r"} <= set(a), sorted(a)
# the deformed skeleton is the SD one: the head is bigger relative to the body
assert a != b
PY
  rc=$?
  check "spot: report has the embed time, both skeletons written ($(tail -1 py.txt))" "[ $rc -eq 0 ]"
else
  echo "skipped: $meshes/spot.obj not found"
fi
printf 'v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n' >cube.obj
printf 'f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n' >>cube.obj
expect_error "a cube cannot be embedded" "--skeleton" cube_sd.obj "$chibify" cube.obj -o cube_sd.obj
check "a cube cannot be embedded: the advice names --template and --hint" "grep -q -- --template err.txt && grep -q -- --hint err.txt"

# 4. errors
printf 'v 0 0 0\nv 1 0 0\nf 1 2 3\n' >broken.obj
expect_error "bad index" "broken.obj" broken_out.obj "$chibify" broken.obj -o broken_out.obj --skeleton human.skel
expect_error "missing input" "missing.obj" x.obj "$chibify" missing.obj -o x.obj
expect_error "head ratio 1" "rho_H" y.obj "$chibify" --sample human -o y.obj --head-ratio 1
expect_error "head ratio text" "expects a number" y.obj "$chibify" --sample human -o y.obj --head-ratio abc
expect_error "unknown option" "unknown option" y.obj "$chibify" --sample human -o y.obj --frobnicate
expect_error "no output" "no output" "" "$chibify" --sample human
expect_error "bad weights" "5 comma-separated" y.obj "$chibify" --sample human -o y.obj --weights 1,2
expect_error "bad stretch file" "not a vertex index" y.obj sh -c "printf '3\n-1\n' >marks.txt; \"$chibify\" --sample human -o y.obj --stretch marks.txt:2"
expect_error "bad skeleton" "skeleton" y.obj sh -c "printf 'joint a 0 0 0 - -\n' >one.skel; \"$chibify\" --sample human -o y.obj --skeleton one.skel"
expect_error "unknown extension" "extension" y.xyz "$chibify" --sample human -o y.xyz
expect_error "bad up axis" "--up" y.obj "$chibify" --sample human -o y.obj --up w
expect_error "bad threads" "--threads" y.obj "$chibify" --sample human -o y.obj --threads -1
expect_error "bad preview size" "--preview-size" y.obj "$chibify" --sample human -o y.obj --preview-size 10x10
# errors found after the work is done still leave no output at all
expect_error "unknown preview bone" "--preview-weights" y.obj "$chibify" --sample human -o y.obj --preview y.png \
  --save-skeleton y.skel --report y.json --preview-weights no_such_joint
check "unknown preview bone: no file written" "[ ! -e y.png ] && [ ! -e y.skel ] && [ ! -e y.json ]"
expect_error "report folder missing" "no_such_dir" y.obj "$chibify" --sample human -o y.obj --report no_such_dir/y.json
expect_error "two outputs, one file" "-o and --save-input" y.obj "$chibify" --sample human -o y.obj --save-input y.obj

# 4b. misuse of the file contract: inputs that are not regular files are refused at once (never
# read forever nor blocked on), outputs that are an input or each other under another name
# (hard link, symbolic link, ..) are refused before any work
mkfifo fifo.obj fifo.txt
expect_error "FIFO as input" "fifo.obj': it is a FIFO" y.obj timeout 10 "$chibify" fifo.obj -o y.obj
expect_error "FIFO as --importance" "--importance: cannot read 'fifo.txt': it is a FIFO" y.obj \
  timeout 10 "$chibify" --sample human -o y.obj --importance fifo.txt
expect_error "FIFO as --skeleton" "fifo.txt': it is a FIFO" y.obj timeout 10 "$chibify" --sample human -o y.obj --skeleton fifo.txt
expect_error "/dev/zero as --importance" "'/dev/zero': it is a character device" y.obj \
  timeout 10 "$chibify" --sample human -o y.obj --importance /dev/zero
mkdir -p list_dir
expect_error "a directory as a vertex list" "--stretch: cannot read 'list_dir': it is a directory" y.obj \
  timeout 10 "$chibify" --sample human -o y.obj --stretch list_dir:2
expect_error "a directory as --enlarge" "list_dir': it is a directory" y.obj \
  timeout 10 "$chibify" --sample human -o y.obj --enlarge list_dir:2
"$chibify" --sample human -o src.obj --quiet
sum=$(md5sum <src.obj)
ln -f src.obj hard.obj && ln -sf src.obj sym.obj
expect_error "output is a hard link to the input" "'hard.obj' is the input" "" "$chibify" src.obj -o hard.obj
expect_error "output is a symbolic link to the input" "'sym.obj' is the input" "" "$chibify" src.obj -o sym.obj
expect_error "output names the input through .." "is the input" "" "$chibify" src.obj -o "../$(basename "$PWD")/src.obj"
expect_error "--save-input is a symbolic link to --importance" "is the importance file" y.obj \
  "$chibify" --sample human -o y.obj --importance hard.obj --save-input sym.obj
expect_error "--report is a hard link to --save-skeleton" "given to both --report and --save-skeleton" y.obj \
  "$chibify" --sample human -o y.obj --save-skeleton src.obj --report hard.obj
ln -sf not_yet.obj dangling.obj
expect_error "--save-input is a dangling link to -o" "given to both -o and --save-input" not_yet.obj \
  "$chibify" --sample human -o not_yet.obj --save-input dangling.obj
check "links to the input: input untouched" "[ \"\$(md5sum <src.obj)\" = \"$sum\" ]"
# values so large that the solve would go wrong are refused by name, with the range
n=$(grep -c '^v ' src.obj)
python3 -c "import sys; n=int(sys.argv[1]); print('\n'.join(['1'] * (n - 1) + ['1e300']))" "$n" >huge.txt
expect_error "huge importance" "--importance: huge.txt line $n: '1e300' is not a number in \[0, 1e6\]" y.obj \
  "$chibify" --sample human -o y.obj --importance huge.txt
expect_error "huge weight" "--weights: ws = 1e+308 is out of range; energy weights must be in \[0, 1e6\]" y.obj \
  "$chibify" --sample human -o y.obj --weights 1,0.3,0.2,1e308,1
expect_error "negative weight" "wp = -1 is out of range" y.obj "$chibify" --sample human -o y.obj --weights -1,0.3,0.2,10,1
expect_error "huge head ratio" "--head-ratio 1e+300 is out of range; ratios must be <= 1e6" y.obj \
  "$chibify" --sample human -o y.obj --head-ratio 1e300
check "help: names the range of the weights" "\"$chibify\" --help | grep -q 'each in \[0, 1e6\]'"

# 4c. SIGINT, SIGTERM, SIGHUP while a file is being written leave no temporary file: chibify is
# stopped (SIGSTOP) as soon as a .chibi-tmp file appears, then sent the signal and continued
if [ -f "$meshes/armadillo.obj" ]; then
  # (--trust-skeleton: the embedded skeleton may not pass the trust check; the signals are the point here)
  sig_args=("$meshes/armadillo.obj" -o sig.obj --save-input sig_in.obj --quiet --trust-skeleton)
else
  echo "note: $meshes/armadillo.obj not found, the signal tests use --sample human"
  sig_args=(--sample human -o sig.obj --save-input sig_in.obj --quiet)
fi
for sig in TERM INT HUP; do
  mkdir -p sig_$sig && rm -f sig_$sig/*
  python3 - "$sig" "$chibify" "${sig_args[@]}" <<'PY' >py.txt 2>&1
import os, signal, subprocess, sys, time
sig = getattr(signal, "SIG" + sys.argv[1])
os.chdir("sig_" + sys.argv[1])
tmp = lambda: [f for f in os.listdir(".") if "chibi-tmp" in f]
for attempt in range(5):  # the write may be too quick to be caught; try again
    p = subprocess.Popen(sys.argv[2:])
    caught, rc = False, None
    while rc is None and p.poll() is None:
        if tmp():
            os.kill(p.pid, signal.SIGSTOP)
            _, status = os.waitpid(p.pid, os.WUNTRACED)
            if not os.WIFSTOPPED(status):  # it ended first
                rc = -os.WTERMSIG(status) if os.WIFSIGNALED(status) else os.WEXITSTATUS(status)
                p.returncode = rc
                break
            caught = bool(tmp())  # frozen: the temporary file is really there
            os.kill(p.pid, sig)
            os.kill(p.pid, signal.SIGCONT)
            break
    if rc is None:
        rc = p.wait()
    if caught:
        assert rc == -sig, "exit %d, expected death by signal %d" % (rc, sig)
        assert not tmp(), "left behind: %s" % tmp()
        print("caught a temporary file on attempt %d; removed" % (attempt + 1))
        sys.exit(0)
    assert not tmp(), "left behind: %s" % tmp()
    for f in os.listdir("."):
        os.remove(f)
print("never caught a temporary file in flight (writes too fast)")
PY
  rc=$?
  check "SIG$sig during writing: no temporary file left ($(tail -1 py.txt))" "[ $rc -eq 0 ]"
  echo "SIG$sig: $(tail -1 py.txt)"
done

# 4d. the skeleton trust check: a skeleton that does not fit the mesh stops chibify (exit 2, one
# line naming the joint and the fix, nothing written) unless --trust-skeleton is given; a user's
# skeleton file goes through the same check as an embedded one. The corruptions of the sample
# human's skeleton: the neck joint moved up to the eyes, the arm chains shrunk into the chest.
python3 - human.skel <<'PY' >py.txt 2>&1
import sys
rows = [l.split() for l in open(sys.argv[1])]
pos = {r[1]: [float(x) for x in r[2:5]] for r in rows if r and r[0] == "joint"}
def write(path, moved):
    with open(path, "w") as f:
        for r in rows:
            if r and r[0] == "joint" and r[1] in moved:
                r = r[:2] + ["%.9g" % x for x in moved[r[1]]] + r[5:]
            f.write(" ".join(r) + "\n")
n, h, c = pos["neck"], pos["head"], pos["chest"]
write("neck_eyes.skel", {"neck": [n[k] + 0.55 * (h[k] - n[k]) for k in range(3)]})
write("arms_chest.skel", {j: [c[k] + 0.3 * (pos[j][k] - c[k]) for k in range(3)]
                          for j in pos if j.split("_")[0] in ("shoulder", "elbow", "wrist")})
PY
rc=$?
check "trust: corrupted skeletons written ($(tail -1 py.txt))" "[ $rc -eq 0 ] && [ -s neck_eyes.skel ] && [ -s arms_chest.skel ]"
expect_error "trust: neck at the eyes is refused" "joint 'neck'" ne.obj \
  "$chibify" --sample human --skeleton neck_eyes.skel -o ne.obj --report ne.json --save-skeleton ne.skel
check "trust: neck at the eyes: the fix and the way out named" \
  "grep -q -- '--hint neck=X,Y,Z' err.txt && grep -q -- '--skeleton FILE' err.txt && grep -q -- '--trust-skeleton' err.txt"
check "trust: neck at the eyes: no report, no skeleton written" "[ ! -e ne.json ] && [ ! -e ne.skel ]"
expect_error "trust: arms in the chest are refused" "joint 'wrist_l'" ac.obj \
  "$chibify" --sample human --skeleton arms_chest.skel -o ac.obj --report ac.json
check "trust: arms in the chest: one more finding (wrist_r) counted" "grep -q '(and 1 more finding)' err.txt"
"$chibify" --sample human --skeleton neck_eyes.skel -o ne.obj --report ne.json --trust-skeleton >out.txt 2>err.txt
rc=$?
check "trust: --trust-skeleton goes on ($(head -c 300 err.txt))" "[ $rc -eq 0 ] && [ -s ne.obj ] && [ -s ne.json ]"
check "trust: --trust-skeleton prints the finding as a warning" \
  "grep -q \"chibify: warning: untrusted skeleton: joint 'neck'\" err.txt"
python3 - ne.json <<'PY' >py.txt 2>&1
import json, sys
t = json.load(open(sys.argv[1]))["skeleton_trust"]
assert t["trusted"] is False, t
assert len(t["findings"]) == 1 and t["findings"][0].startswith("joint 'neck': "), t["findings"]
bad = [m for m in t["measurements"] if not m["passed"]]
assert [(m["check"], m["joint"]) for m in bad] == [("head_ratio", "neck")], bad
assert bad[0]["value"] > bad[0]["high"] == 10, bad
PY
rc=$?
check "trust: the report carries the finding ($(tail -1 py.txt))" "[ $rc -eq 0 ]"
check "help: lists --trust-skeleton" "\"$chibify\" --help | grep -q -- --trust-skeleton"

# 5. usage: --help on stdout with exit 0; no arguments at all: the usage on stderr, exit 2
"$chibify" --help >help.txt 2>err.txt; rc=$?
check "help: exit 0 and lists the flags" "[ $rc -eq 0 ] && grep -q -- --head-ratio help.txt && grep -q -- --threads help.txt"
check "help: nothing on stderr" "[ ! -s err.txt ]"
"$chibify" >out.txt 2>err.txt; rc=$?
check "no arguments: exit 2 (got $rc)" "[ $rc -eq 2 ]"
check "no arguments: the usage on stderr, nothing on stdout" "cmp -s err.txt help.txt && [ ! -s out.txt ]"

# 6. --threads: the result does not depend on it
"$chibify" --sample quadruped -o q1.obj --threads 1 --quiet && "$chibify" --sample quadruped -o q2.obj --threads 2 --quiet
rc=$?
check "threads: exit 0 and the same mesh on 1 and 2 threads" "[ $rc -eq 0 ] && cmp -s q1.obj q2.obj && cmp -s q1.obj quadruped.obj"

# 7. meshes that are not characters, or characters in a hostile form: exit 2, one line, nothing
# written (these crashed with SIGSEGV or std::bad_alloc in the embedding)
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' >tri.obj
printf 'v 1 1 1\nv 1 1 1\nv 1 1 1\nv 5 6 7\nf 1 2 3\n' >equal.obj
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1\nf 1 1 8\nf 4 6 4\nf 7 7 7\nf 3 3 5\n' >degfaces.obj
expect_error "one triangle" "flat or degenerate" tri_sd.obj "$chibify" tri.obj -o tri_sd.obj
expect_error "equal face corners, a vertex in no face" "bounding box 0 by 0 by 0" equal_sd.obj "$chibify" equal.obj -o equal_sd.obj
expect_error "only degenerate faces" "encloses almost no volume" degfaces_sd.obj \
  "$chibify" degfaces.obj -o degfaces_sd.obj --report degfaces.json
check "only degenerate faces: no report" "[ ! -e degfaces.json ]"
"$chibify" --sample human --save-input h.obj -o h_sd.obj --quiet
nv=$(grep -c '^v ' h.obj)
{ cat h.obj; echo "v 1e30 1e30 1e30"; echo "f 1 2 $((nv + 1))"; } >far.obj
expect_error "the sample human plus a vertex at 1e30" "vertex $nv lies" far_sd.obj "$chibify" far.obj -o far_sd.obj
python3 - h.obj >two.obj <<'PY'
import sys
lines = open(sys.argv[1]).read().splitlines()
v = [l for l in lines if l.startswith("v ")]
f = [l.split()[1:] for l in lines if l.startswith("f ")]
for dx in (0, 1000):
    for l in v:
        x, y, z = map(float, l.split()[1:4])
        print("v", x + dx, y, z)
for off in (0, len(v)):
    for c in f:
        print("f", *[str(int(t.split("/")[0]) + off) for t in c])
PY
expect_error "two sample humans 1000 apart" "pieces lie far apart" two_sd.obj "$chibify" two.obj -o two_sd.obj
python3 - >ball.obj <<'PY'
import math
n, m = 24, 12
for i in range(m + 1):
    for j in range(n):
        t, p = math.pi * i / m, 2 * math.pi * j / n
        print("v", math.sin(t) * math.cos(p), math.cos(t), math.sin(t) * math.sin(p))
for i in range(m):
    for j in range(n):
        a, b, c, d = i * n + j, i * n + (j + 1) % n, (i + 1) * n + (j + 1) % n, (i + 1) * n + j
        print("f", a + 1, b + 1, c + 1)
        print("f", a + 1, c + 1, d + 1)
PY
expect_error "a closed ball" "embedding_failed\\|no human or quadruped layout\\|neither a standing human" ball_sd.obj \
  "$chibify" ball.obj -o ball_sd.obj
check "a closed ball: not 'no volume'" "! grep -q 'no volume\\|no solid' err.txt"

# invariance, the whole way (embedding, weights, the mesh-counted rho_H, the solve): the sample
# human read from OBJ, scaled by 1000, and turned Z up (given --up z), gives the same SD mesh
# scaled and turned back (to float-text rounding: 1e-6 of the height; Z up exactly)
"$chibify" --sample human -o inv_base.obj --save-input inv_in.obj --quiet
python3 - inv_in.obj <<'PY'
import sys
L = open(sys.argv[1]).read().splitlines()
def xf(f, name):
    with open(name, "w") as o:
        for l in L:
            if l.startswith("v "):
                x, y, z = map(float, l.split()[1:4])
                l = "v %.17g %.17g %.17g" % f(x, y, z)
            o.write(l + "\n")
xf(lambda x, y, z: (1000 * x, 1000 * y, 1000 * z), "inv_s1000.obj")
xf(lambda x, y, z: (x, -z, y), "inv_zup.obj")
PY
"$chibify" inv_in.obj -o inv_sd.obj --template human --quiet
"$chibify" inv_s1000.obj -o inv_s1000_sd.obj --template human --quiet
"$chibify" inv_zup.obj -o inv_zup_sd.obj --template human --up z --quiet
python3 - <<'PY' >py.txt 2>&1
import math
def V(n): return [tuple(map(float, l.split()[1:4])) for l in open(n) if l.startswith("v ")]
a, b, c = V("inv_sd.obj"), V("inv_s1000_sd.obj"), V("inv_zup_sd.obj")
assert len(a) == len(b) == len(c) > 1000, (len(a), len(b), len(c))
H = max(p[1] for p in a) - min(p[1] for p in a)
ds = max(math.dist(p, (q[0] / 1000, q[1] / 1000, q[2] / 1000)) for p, q in zip(a, b)) / H
dz = max(math.dist(p, (q[0], q[2], -q[1])) for p, q in zip(a, c)) / H
assert ds < 1e-6 and dz < 1e-9, (ds, dz)
print("x1000: %.1e of the height, Z up: %.1e" % (ds, dz))
PY
rc=$?
check "invariance: x1000 and Z up give the same SD mesh ($(tail -1 py.txt))" "[ $rc -eq 0 ]"

echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
