#!/usr/bin/env bash
# Builds the libFuzzer harnesses (tests/fuzz) with clang + ASan + UBSan in their own build dir
# and runs each, one at a time, in a single process (no -jobs/-fork), for SECONDS (default 60), starting from the
# committed seed corpora. New corpus entries go to build-fuzz/corpus/<harness> (not committed);
# crashes to build-fuzz/artifacts/. Needs: apt-get install clang-14 libclang-rt-14-dev
#   tools/fuzz.sh [seconds] [scene|mesh|vdb ...]
# Environment: BUILD_DIR (default build-fuzz), JOBS (default 1).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$root/build-fuzz}
seconds=${1:-60}
shift || true
harnesses=("$@")
((${#harnesses[@]})) || harnesses=(scene mesh vdb)

cc=${CC:-clang-14}
cxx=${CXX:-clang++-14}
command -v "$cxx" >/dev/null || { echo "fuzz.sh: $cxx not found (apt-get install clang-14 libclang-rt-14-dev)" >&2; exit 2; }

CC=$cc CXX=$cxx cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DMFRT_FUZZ=ON -DMFRT_BUILD_TESTS=OFF -DMFRT_BUILD_BENCHMARKS=OFF >/dev/null
targets=()
for h in "${harnesses[@]}"; do targets+=("mfrt_fuzz_$h"); done
cmake --build "$build" -j "${JOBS:-1}" --target "${targets[@]}"

mkdir -p "$build/artifacts"
status=0
for h in "${harnesses[@]}"; do
  corpus=$build/corpus/$h
  mkdir -p "$corpus"
  echo "== fuzzing $h for ${seconds}s"
  # Memory and time limits: a 2 GB RSS or a 10 s input is a finding (absurd allocation, hang).
  ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0:allocator_may_return_null=1} \
  UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1} \
  "$build/tests/fuzz/mfrt_fuzz_$h" -max_total_time="$seconds" \
    -rss_limit_mb=2048 -timeout=10 -max_len=65536 -print_final_stats=1 \
    -artifact_prefix="$build/artifacts/$h-" "$corpus" "$root/tests/fuzz/corpus/$h" || status=1
done
exit $status
