#!/usr/bin/env bash
# Builds the libraries and the GoogleTest suite with AddressSanitizer + UndefinedBehaviorSanitizer
# (clang) and runs ctest there. Any ASan report or UBSan diagnostic fails the test that triggered
# it (halt_on_error; third-party false positives in tests/fuzz/ubsan.supp). Leak checking is off:
# TBB, Embree and OpenVDB keep process-lifetime singletons that LSan reports as leaks.
#
# Sized for a 2-core machine (issue 19: a separate gcc ASan build of everything did not fit a
# session): it shares tools/fuzz.sh's build dir and instrumentation (MFRT_FUZZ: clang,
# -fsanitize=fuzzer-no-link,address,undefined, RelWithDebInfo), so the libraries the fuzzers
# built are reused as they are and only the rest is compiled, through ccache; and it builds only
# what the suite needs: no benchmarks, no Python module (the interpreter is not instrumented),
# no MPI (the MPI tests skip with their reason: mpirun's own processes are not instrumented).
#   tools/sanitize.sh [ctest args...]      e.g. tools/sanitize.sh -L fast
# Environment: BUILD_DIR (default build-fuzz), JOBS (default 2).
# Needs: apt-get install clang-14 libclang-rt-14-dev
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$root/build-fuzz}
jobs=${JOBS:-2}
cc=${CC:-clang-14}
cxx=${CXX:-clang++-14}
command -v "$cxx" >/dev/null || { echo "sanitize.sh: $cxx not found (apt-get install clang-14 libclang-rt-14-dev)" >&2; exit 2; }

CC=$cc CXX=$cxx cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DMFRT_FUZZ=ON -DMFRT_BUILD_TESTS=ON -DMFRT_BUILD_BENCHMARKS=OFF -DMFRT_BUILD_PYTHON=OFF \
  -DCMAKE_DISABLE_FIND_PACKAGE_MPI=ON >/dev/null
start=$(date +%s)
cmake --build "$build" -j "$jobs"
echo "== build took $(( $(date +%s) - start )) s"

# Reports go to files (log_path), not to the test's output: a test that runs the mfrt binary
# and expects it to fail would otherwise pass when the child stopped on a report (ASan aborts;
# UBSan's halt exits with 1, the CLI's own error code), its stderr captured by the test and
# never shown. Any report file fails the run; they are printed after ctest.
logs=$build/sanitizer-logs
rm -rf "$logs" && mkdir -p "$logs"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0:abort_on_error=1:strict_string_checks=1:log_path=$logs/asan}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1:suppressions=$root/tests/fuzz/ubsan.supp:log_path=$logs/ubsan}
echo "== not in this run: Python.pytest (no Python module), MpiRender.* (skip: no MPI)"
start=$(date +%s)
status=0
ctest --test-dir "$build" -j "$jobs" --output-on-failure --timeout 1800 "$@" || status=$?
echo "== tests took $(( $(date +%s) - start )) s"
if compgen -G "$logs/*" >/dev/null; then
  echo "== sanitizer reports (in $logs):"
  for f in "$logs"/*; do echo "--- $f"; cat "$f"; done
  status=1
fi
exit $status
