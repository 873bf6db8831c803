#!/usr/bin/env bash
# chibify --batch (examples/chibify/batch.hpp): a folder mixing good characters (the built-in
# samples written as OBJ and PLY) and bad files (empty, garbage, a flat mesh, non-mesh names): one
# JSON line per character in sorted order plus a summary, statuses and exit codes, outputs
# byte-identical for --jobs 1 and --jobs 2 and to a single chibify run, failed characters write
# nothing, inputs untouched, collisions refused, a child killed by a signal while writing (SIGXFSZ
# from ulimit -f) stops only itself, SIGTERM to the batch leaves nothing behind, usage errors.
# With MESHES_DIR (../shared/data/meshes), also a character that runs out of memory (ulimit -v).
# usage: test_batch.sh CHIBIFY WORK_DIR [MESHES_DIR]
set -u
chibify=$1 work=$2 meshes=${3:-}
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAILED: $*"; }
check() { if eval "$2"; then ok; else bad "$1"; fi; }
no_staging() { [ -z "$(find . -name '.chibify-batch-*')" ] && [ -z "$(find . -name '*chibi-tmp*')" ]; }

# the folder: two characters, three bad mesh files, two files that are not meshes
mkdir in
"$chibify" --sample human -o h.obj --save-input in/human.obj --quiet &&
  "$chibify" --sample quadruped -o q.obj --save-input in/quadruped.ply --quiet
check "samples written as inputs" "[ \$? -eq 0 ] && [ -s in/human.obj ] && [ -s in/quadruped.ply ]"
: >in/empty.obj
yes 'garbage' | head -c 3000 >in/garbage.stl
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' >in/flat.obj
echo notes >in/notes.txt
echo readme >in/README
(cd in && md5sum * >../inputs.md5)
flags=(--head-ratio 3)
"$chibify" in/human.obj -o ref_human.obj "${flags[@]}" --quiet && "$chibify" in/quadruped.ply -o ref_quadruped.obj "${flags[@]}" --quiet
check "single runs for reference" "[ \$? -eq 0 ]"

# 1. --jobs 1 and --jobs 2: the same lines and byte-identical outputs, the same as single runs
for j in 1 2; do
  t0=$EPOCHREALTIME
  "$chibify" --batch in -o out$j --jobs $j "${flags[@]}" >lines$j.txt 2>err$j.txt
  rc=$?
  echo "--jobs $j: $(((${EPOCHREALTIME/./} - ${t0/./}) / 1000)) ms"
  check "jobs $j: exit code 1 (some failed; got $rc)" "[ $rc -eq 1 ]"
  check "jobs $j: nothing on stderr ($(head -c 300 err$j.txt))" "[ ! -s err$j.txt ]"
  check "jobs $j: OUT_DIR holds the two characters only" "[ \"\$(ls -A out$j | tr '\n' ' ')\" = 'human.obj quadruped.obj ' ]"
  check "jobs $j: no staging folder or temporary file left" "no_staging"
done
check "jobs 1 and 2: byte-identical outputs" "cmp -s out1/human.obj out2/human.obj && cmp -s out1/quadruped.obj out2/quadruped.obj"
check "batch = single runs (the flags passed through)" "cmp -s out1/human.obj ref_human.obj && cmp -s out1/quadruped.obj ref_quadruped.obj"
check "the SD meshes differ from the inputs" "! cmp -s out1/human.obj in/human.obj"

# 2. --format glb with a preview and a report per character; OUT_DIR created
"$chibify" --batch in -o out3/sub --jobs 2 --format glb --preview .png --report _report.json "${flags[@]}" >lines3.txt 2>err3.txt
rc=$?
check "glb + preview + report: exit 1 ($(head -c 300 err3.txt))" "[ $rc -eq 1 ]"
check "glb + preview + report: the files" \
  "[ \"\$(ls out3/sub | tr '\n' ' ')\" = 'human.glb human.png human_report.json quadruped.glb quadruped.png quadruped_report.json ' ]"

# 3. OUT_DIR = IN_DIR: an output that is an input is refused (its own or another's), the rest runs
# (a .glb input too); two characters with one output name are both refused
mkdir io two
cp in/human.obj io/a.obj && cp in/quadruped.ply io/a.ply && cp in/quadruped.ply io/q.ply
python3 "$here/obj_to_gltf.py" in/human.obj io/g.glb  # glTF input is read too
(cd io && md5sum * >../io.md5)
"$chibify" --batch io -o io --jobs 2 >lines4.txt 2>err4.txt
rc4=$?
cp in/flat.obj two/b.obj && cp in/garbage.stl two/b.stl && cp in/human.obj two/c.obj
"$chibify" --batch two -o out5 --jobs 2 >lines5.txt 2>err5.txt
rc5=$?
check "OUT_DIR = IN_DIR and collisions: exit 1" "[ $rc4 -eq 1 ] && [ $rc5 -eq 1 ]"
check "OUT_DIR = IN_DIR: inputs untouched, g.obj and q.obj written" \
  "(cd io && md5sum -c --quiet ../io.md5) && [ -s io/g.obj ] && [ -s io/q.obj ] && [ \$(ls io | wc -l) -eq 6 ]"
check "collisions: nothing written for b" "[ \"\$(ls out5)\" = c.obj ]"

# 4. a child killed by a signal while it writes (SIGXFSZ: the file size limit between the sizes of
# the two outputs) fails alone, reported with its signal; it writes nothing, the other is intact
small=$(stat -c %s out1/human.obj) big=$(stat -c %s out1/quadruped.obj) small_name=human big_name=quadruped
if [ "$small" -gt "$big" ]; then
  t=$small small=$big big=$t small_name=quadruped big_name=human
fi
(ulimit -c 0 && ulimit -f $(((small + big) / 2048)) && exec "$chibify" --batch in -o out6 --jobs 2 "${flags[@]}") >lines6.txt 2>err6.txt
rc=$?
check "signal while writing: exit 1 (got $rc)" "[ $rc -eq 1 ]"
check "signal while writing: its output not written, the other byte-identical" \
  "[ \"\$(ls out6)\" = $small_name.obj ] && cmp -s out6/$small_name.obj out1/$small_name.obj && no_staging"

# 5. SIGTERM to the batch while a character runs (the fourth, human.obj: its staging folder 3 has
# its stderr file): the children end, nothing is left behind, the batch ends by the signal
for attempt in 1 2 3 4 5; do
  out=out7_$attempt
  "$chibify" --batch in -o $out --jobs 1 "${flags[@]}" >$out.txt 2>/dev/null &
  pid=$!
  while kill -0 $pid 2>/dev/null && ! compgen -G "$out/.chibify-batch-*/3/stderr.txt" >/dev/null; do sleep 0.001; done
  kill -TERM $pid 2>/dev/null
  wait $pid
  rc=$?
  [ $rc -eq 143 ] && break  # else it had finished: try again
done
echo "SIGTERM: exit $rc on attempt $attempt, $(wc -l <$out.txt) lines printed"
check "SIGTERM: the batch ends by the signal, leaving no staging folder (exit $rc)" \
  "[ $rc -eq 143 ] && [ -z \"\$(ls -A $out)\" ]"

# 4b. a character that runs out of memory (the armadillo, 97 MB, under ulimit -v 50 MB, with the
# sample human that needs about 15 MB): it fails alone, the batch goes on
if [ -n "$meshes" ] && [ -f "$meshes/armadillo.obj" ]; then
  mkdir oom_in && cp in/human.obj "$meshes/armadillo.obj" oom_in/
  (ulimit -v 50000 && exec "$chibify" --batch oom_in -o out11 --jobs 1 --threads 1 --trust-skeleton "${flags[@]}") \
    >lines11.txt 2>err11.txt
  rc=$?
  check "out of memory: exit 1, the armadillo failed (bad_alloc or a signal), the human written ($(cut -c1-200 lines11.txt | head -1))" \
    "[ $rc -eq 1 ] && head -1 lines11.txt | grep -q '\"status\": \"failed\".*\\(bad_alloc\\|\"signal\": [0-9]\\)' && [ \"\$(ls out11)\" = human.obj ] && cmp -s out11/human.obj out1/human.obj"
else
  echo "skipped (out of memory): no armadillo.obj in '$meshes'"
fi

# 5b. the reader of the lines goes away (| head -c 1): the batch still does every character
"$chibify" --batch in -o out10 --jobs 1 "${flags[@]}" 2>err10.txt | head -c 1 >/dev/null
rc=${PIPESTATUS[0]}
check "stdout closed early: every character still done (exit $rc, $(head -c 200 err10.txt))" \
  "[ $rc -eq 1 ] && cmp -s out10/human.obj out1/human.obj && cmp -s out10/quadruped.obj out1/quadruped.obj && no_staging"

# the JSON lines of every run above
python3 - "$big_name" "$out.txt" <<'PY' >py.txt 2>&1
import json, os, signal, sys
def lines(path):
    return [json.loads(l) for l in open(path)]
def batch(path, out, jobs, ext):  # the lines of a run over in/
    ls = lines(path)
    assert len(ls) == 6, len(ls)
    names = ["empty.obj", "flat.obj", "garbage.stl", "human.obj", "quadruped.ply"]
    assert [l["input"] for l in ls[:5]] == ["in/" + n for n in names], [l.get("input") for l in ls]
    for l, n in zip(ls, names):
        good = n in ("human.obj", "quadruped.ply")
        assert l["status"] == ("ok" if good else "failed"), l
        assert l["exit_code"] == (0 if good else 2) and l["signal"] is None, l
        assert isinstance(l["warnings"], list) and l["wall_ms"] > 0, l
        if good:
            stem = n.split(".")[0]
            assert l["error"] is None and l["output"] == os.path.join(out, stem + "." + ext), l
            assert l["files"][0] == l["output"] and all(os.path.isfile(f) for f in l["files"]), l
            t = l["timings_ms"]
            assert all(t[k] >= 0 for k in ("load", "embed", "weights", "assemble", "solve", "write", "total")), t
        else:
            assert l["output"] is None and l["files"] == [] and l["timings_ms"] == {}, l
            assert l["error"].startswith("chibify: "), l
            assert n == "flat.obj" or ("in/" + n) in l["error"], l  # the reader's errors name the file
    assert "no triangles" in ls[0]["error"] and "flat or degenerate" in ls[1]["error"], ls[:2]
    s = ls[5]["summary"]
    assert (s["characters"], s["ok"], s["failed"], s["ignored"], s["jobs"]) == (5, 2, 3, 2, jobs), s
    return ls
def glb():
    ls = batch("lines3.txt", "out3/sub", 2, "glb")
    for s in ("human", "quadruped"):
        assert open("out3/sub/%s.glb" % s, "rb").read(4) == b"glTF"
        assert open("out3/sub/%s.png" % s, "rb").read(8) == b"\x89PNG\r\n\x1a\n"
        r = json.load(open("out3/sub/%s_report.json" % s))
        assert abs(r["proportions"]["requested"]["head_ratio"] - 3) < 1e-12, r["proportions"]
    assert ls[3]["files"] == ["out3/sub/human.glb", "out3/sub/human.png", "out3/sub/human_report.json"], ls[3]
def collisions():
    a, b, g, q, s = lines("lines4.txt")
    assert g["status"] == "ok" and g["output"] == "io/g.obj", g
    assert a["status"] == b["status"] == "failed" and a["exit_code"] is None and b["exit_code"] is None, (a, b)
    assert "'io/a.obj' is the input" in a["error"], a
    assert "'io/a.obj' is the input 'io/a.obj'" in b["error"], b
    assert q["status"] == "ok" and q["output"] == "io/q.obj", q
    x, y, c, s = lines("lines5.txt")
    assert "'out5/b.obj' would also be written for 'two/b.stl'" in x["error"], x
    assert "'out5/b.obj' would also be written for 'two/b.obj'" in y["error"], y
    assert c["status"] == "ok" and (s["summary"]["ok"], s["summary"]["failed"]) == (1, 2), (c, s)
def killed():
    ls = {l.get("input"): l for l in lines("lines6.txt")}
    big = ls["in/" + ("human.obj" if sys.argv[1] == "human" else "quadruped.ply")]
    assert big["status"] == "failed" and big["exit_code"] is None and big["signal"] == signal.SIGXFSZ, big
    assert big["error"].startswith("chibify --batch: killed by signal %d" % signal.SIGXFSZ), big
    assert big["files"] == [] and big["output"] is None, big
    assert (ls[None]["summary"]["ok"], ls[None]["summary"]["failed"]) == (1, 4), ls[None]
def stopped():  # the three bad files before human.obj, no summary
    ls = lines(sys.argv[2])
    assert len(ls) <= 4 and all(l["status"] == "failed" for l in ls) and "summary" not in ls[-1], ls
checks = [("jobs 1: the JSON lines", lambda: batch("lines1.txt", "out1", 1, "obj")),
          ("jobs 2: the JSON lines", lambda: batch("lines2.txt", "out2", 2, "obj")),
          ("glb + preview + report: lines and files", glb),
          ("OUT_DIR = IN_DIR and collisions: refused by name", collisions),
          ("signal while writing: only that character fails, with its signal", killed),
          ("SIGTERM: the lines printed before", stopped)]
for name, f in checks:
    try:
        f()
        print("%s: ok" % name)
    except Exception as e:
        print("%s: %r" % (name, e))
PY
check "the JSON lines checked ($(grep -c ': ok$' py.txt) of 6 groups)" "[ \$(grep -c ': ok$' py.txt) -eq 6 ]"
grep -v ': ok$' py.txt | sed 's/^/FAILED: /'

# 6. usage errors: exit 2, one line on stderr, nothing on stdout, OUT_DIR not created
usage() {  # usage NAME NEEDLE ARGS...
  local name=$1 needle=$2; shift 2
  "$chibify" "$@" >out.txt 2>err.txt
  local rc=$?
  check "$name: exit 2, one line, nothing on stdout (got $rc: $(head -c 300 err.txt))" \
    "[ $rc -eq 2 ] && [ \$(wc -l <err.txt) -eq 1 ] && [ ! -s out.txt ] && grep -q -- \"$needle\" err.txt"
  check "$name: no OUT_DIR" "[ ! -e out8 ]"
}
usage "IN_DIR missing" "'missing' is not a folder" --batch missing -o out8
usage "IN_DIR is a file" "is not a folder" --batch in/human.obj -o out8
usage "unknown format" "--format expects obj, off, ply, stl, glb or gltf, got 'xyz'" --batch in -o out8 --format xyz
usage "a path as a suffix" "takes a suffix" --batch in -o out8 --preview pics/x.png
usage "a bad value for every character" "ratios must be <= 1e6" --batch in -o out8 --head-ratio 1e300
usage "two outputs, one name" "given to both -o and --save-input" --batch in -o out8 --save-input .obj
usage "an input with --batch" "give no INPUT" --batch in in/human.obj -o out8
usage "--sample with --batch" "give no INPUT and no --sample" --batch in --sample human -o out8
usage "no -o" "needs -o OUT_DIR" --batch in
usage "--jobs without --batch" "go with --batch" --sample human -o out8/x.obj --jobs 2
usage "bad --jobs" "--jobs expects a whole number" --batch in -o out8 --jobs -1
echo x >afile
usage "OUT_DIR is a file" "'afile' is not a folder" --batch in -o afile
check "help: lists --batch and --jobs" "\"$chibify\" --help | grep -q -- '--batch IN_DIR' && \"$chibify\" --help | grep -q -- --jobs"

# an empty folder: no character, exit 0, the summary only
mkdir empty_dir
"$chibify" --batch empty_dir -o out9 >lines9.txt 2>&1
rc=$?
check "empty folder: exit 0, the summary only" "[ $rc -eq 0 ] && [ \$(wc -l <lines9.txt) -eq 1 ] && grep -q '\"characters\": 0' lines9.txt"

check "inputs untouched by every run" "(cd in && md5sum -c --quiet ../inputs.md5)"
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
