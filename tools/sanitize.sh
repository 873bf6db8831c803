#!/usr/bin/env bash
# The tests under AddressSanitizer + UndefinedBehaviorSanitizer, in build-asan (a developer's
# check before a change lands; CI runs only the README's test command). About 10 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${CHIBI_JOBS:-2}
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCHIBI_SANITIZE=address,undefined \
      -DCHIBI_BUILD_EXAMPLES=OFF >/dev/null
cmake --build build-asan -j"$jobs"
ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j"$jobs" -E "consumer|single_header_up_to_date|layout|format|portability"
