#!/usr/bin/env bash
# Builds the libFuzzer harnesses (tests/fuzz) with clang + ASan + UBSan in their own build dir
# and runs each, one at a time, in a single process (no -jobs/-fork), for SECONDS (default 60), starting from the
# committed seed corpora. New corpus entries go to build-fuzz/corpus/<harness> (not committed);
# crashes to build-fuzz/artifacts/. Needs: apt-get install clang-14 libclang-rt-14-dev
#   tools/fuzz.sh [seconds] [scene|mesh|vdb|convert ...]
# Environment: BUILD_DIR (default build-fuzz), JOBS (default 1).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$root/build-fuzz}
seconds=${1:-60}
shift || true
harnesses=("$@")
((${#harnesses[@]})) || harnesses=(scene mesh vdb convert)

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
  # vdb: OpenVDB allocates sizes read from the file before checking them. mfrt's structure
  # check (volume/vdb_file.cpp) refuses the header-level ones (strings, metadata, descriptors)
  # and, for the tree types it models, every chunk size inside the tree; in grids it does not
  # model, blosc/zip chunk sizes still reach OpenVDB (up to 64 GiB seen; see
  # tests/hardcases/README.md, case 19); ASan reports each as OOM (a release build gets
  # std::bad_alloc -> IoError, or reserves it transiently). Those are OpenVDB's, so
  # the vdb harness runs in fork mode (one worker at a time) that records OOMs and timeouts
  # and goes on; ASan reports a huge request as a crash, so crashes are recorded (artifacts)
  # and classified afterwards rather than stopping the run. Leaks are not checked: OpenVDB leaks nodes when it
  # throws mid-read.
  extra=()
  [ "$h" = vdb ] && extra=(-fork=1 -ignore_ooms=1 -ignore_timeouts=1 -ignore_crashes=1)
  ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0:allocator_may_return_null=1} \
  LSAN_OPTIONS=${LSAN_OPTIONS:-detect_leaks=0} \
  UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1:suppressions=$root/tests/fuzz/ubsan.supp} \
  "$build/tests/fuzz/mfrt_fuzz_$h" -max_total_time="$seconds" "${extra[@]}" \
    -rss_limit_mb=2048 -timeout=10 -max_len=65536 -print_final_stats=1 -detect_leaks=0 \
    -artifact_prefix="$build/artifacts/$h-" "$corpus" "$root/tests/fuzz/corpus/$h" || status=1
done
exit $status
