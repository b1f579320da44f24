#!/usr/bin/env bash
# Builds the whole test suite with AddressSanitizer + UndefinedBehaviorSanitizer (gcc) in its
# own build dir and runs ctest there. Any ASan report or UBSan diagnostic fails the test that
# triggered it (halt_on_error; third-party false positives in tests/fuzz/ubsan.supp). Leak checking is off: TBB, Embree and OpenVDB keep
# process-lifetime singletons that LSan reports as leaks.
#   tools/sanitize.sh [ctest args...]      e.g. tools/sanitize.sh -L fast
# Environment: BUILD_DIR (default build-asan), JOBS (default 1).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$root/build-asan}
jobs=${JOBS:-1}
flags="-fsanitize=address,undefined -fno-omit-frame-pointer"

cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" -DCMAKE_CXX_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DMFRT_BUILD_BENCHMARKS=OFF >/dev/null
start=$(date +%s)
cmake --build "$build" -j "$jobs"
echo "== build took $(( $(date +%s) - start )) s"

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0:abort_on_error=1:strict_string_checks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1:suppressions=$root/tests/fuzz/ubsan.supp}
start=$(date +%s)
status=0
if [[ $# -gt 0 ]]; then
  ctest --test-dir "$build" -j "$jobs" --output-on-failure --timeout 1200 "$@" || status=$?
else
  ctest --test-dir "$build" -j "$jobs" --output-on-failure --timeout 1200 -LE python || status=$?
  # The Python interpreter is not instrumented: the sanitizer runtimes must be loaded before
  # it loads the instrumented mfrt module, or ASan aborts at import.
  LD_PRELOAD="$(gcc -print-file-name=libasan.so) $(gcc -print-file-name=libubsan.so)" \
    ctest --test-dir "$build" --output-on-failure --timeout 1200 -L python || status=$?
fi
echo "== tests took $(( $(date +%s) - start )) s"
exit $status
