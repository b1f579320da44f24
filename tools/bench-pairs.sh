# Paired frame timings, sourced by the frame benchmarks (tools/packet-bench.sh,
# tools/effect-cost.sh): two variants of one render alternate A B A B, so drift of a shared
# machine cancels in the pairwise ratio; the medians and the ratio's min-max are reported.
# Needs $mfrt (the binary) and $threads set by the caller.

# Median of the numbers on stdin, one per line.
bench_median() { sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }

# bench_render_seconds SCENE [mfrt bench args...] -> median render time of 3 runs, seconds.
bench_render_seconds() {
  "$mfrt" bench "$@" --repeat 3 --threads "$threads" 2>/dev/null |
    sed -n 's/.*render median \([0-9.e+-]*\) s.*/\1/p'
}

# bench_pairs ROUNDS COMMON A B: COMMON, A and B are names of arrays of `mfrt bench`
# arguments (scene first in COMMON); each round times A then B. Sets PAIR_A, PAIR_B (median
# seconds) and PAIR_RATIO, PAIR_LO, PAIR_HI (median, min and max of the rounds' A/B).
bench_pairs() {
  local rounds=$1
  local -n common_args=$2 a_args=$3 b_args=$4
  local a b i as=() bs=() ratios=()
  for ((i = 0; i < rounds; ++i)); do
    a=$(bench_render_seconds "${common_args[@]}" "${a_args[@]}")
    b=$(bench_render_seconds "${common_args[@]}" "${b_args[@]}")
    as+=("$a") bs+=("$b")
    ratios+=("$(awk -v a="$a" -v b="$b" 'BEGIN {print a / b}')")
  done
  PAIR_A=$(printf '%s\n' "${as[@]}" | bench_median)
  PAIR_B=$(printf '%s\n' "${bs[@]}" | bench_median)
  PAIR_RATIO=$(printf '%s\n' "${ratios[@]}" | bench_median)
  PAIR_LO=$(printf '%s\n' "${ratios[@]}" | sort -g | head -1)
  PAIR_HI=$(printf '%s\n' "${ratios[@]}" | sort -g | tail -1)
}
