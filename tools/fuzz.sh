#!/usr/bin/env bash
# Fuzzes with libFuzzer + ASan + UBSan for SECONDS (default 300). Needs Debian's clang (apt-get
# install clang). Crashing inputs are left as crash-* in build-fuzz/; a run prints libFuzzer's
# summary.
#   tools/fuzz.sh [read] [SECONDS]     the file readers (OBJ, OFF, PLY, STL meshes; chibi and TGF skeletons)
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
