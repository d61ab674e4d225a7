#!/usr/bin/env bash
# Instructions per control cycle of BM_itasc_CycleScaling/N (bench_scaling.cpp) by callgrind,
# and where they go: inclusive counts of the cycle's parts per Controller::step call. Counts
# what runs inside the benchmark without its set-up (setUp: the task files, the simulated run).
# Usage: bench/callgrind_scaling.sh [BUILD_DIR] [N ...]   (a Release build without -march=native;
# default N: 1 2 4 8 16; each N runs about 500 cycles or more under valgrind)
set -euo pipefail
bin=${1:-build}/bin/itasc_bench
shift || true
ns=${*:-1 2 4 8 16}
out=$(mktemp -d /tmp/itasc_callgrind.XXXXXX)
printf "%3s %8s %10s %10s %10s %10s %10s %10s %10s\n" N cycles "per cycle" solve "  eigen" consist jacobians correct "rest"
for n in $ns; do
  # callgrind runs the cycle ~50x slower: enough minimum time for >= 500 cycles at every N
  min_time=$(awk -v n="$n" 'BEGIN { printf "%.2f", (n < 4 ? 0.1 : 0.08 * n) }')
  valgrind --tool=callgrind --callgrind-out-file="$out/$n.out" \
    "--toggle-collect=itasc::bench::(anonymous namespace)::BM_itasc_CycleScaling(benchmark::State&)" \
    "--toggle-collect=itasc::bench::(anonymous namespace)::setUp(itasc::bench::(anonymous namespace)::Scaling&)" \
    "$bin" --benchmark_filter="BM_itasc_CycleScaling/$n\$" --benchmark_min_time="$min_time" > /dev/null 2>&1
  read -r I C < <(callgrind_annotate --tree=caller "$out/$n.out" 2>/dev/null | grep -B1 -E "\*  .*Controller::step" |
    grep "< .*BM_itasc_CycleScaling" |
    perl -ne 'if (/^\s*([\d,]+).*\(([\d,]+)x\)/) { ($i,$c)=($1,$2); $i=~s/,//g; $c=~s/,//g; $I+=$i; $C+=$c } END { print "$I $C\n" }')
  incl() {  # inclusive instructions of the functions matching $1, per cycle
    callgrind_annotate --inclusive=yes --threshold=100 "$out/$n.out" 2>/dev/null | { grep -E "$1" || true; } |
      perl -ne 'if (/^\s*([\d,]+)\s/) { ($i=$1)=~s/,//g; $S+=$i } END { printf "%.0f", $S/'"$C"' }'
  }
  solve=$(incl "itasc::VelocitySolver::solve\(")
  eigen=$(incl "itasc::symmetricEigen(Warm)?\(")
  cons=$(incl "itasc::LoopSet::consistency\(")
  jac=$(incl "itasc::LoopSet::jacobians\(")
  corr=$(incl "itasc::EstimationStage::correct\(")
  per=$(awk -v i="$I" -v c="$C" 'BEGIN { printf "%.0f", i / c }')
  rest=$(awk -v p="$per" -v a="$solve" -v b="$cons" -v d="$jac" -v e="$corr" 'BEGIN { printf "%.0f", p - a - b - d - e }')
  printf "%3s %8s %10s %10s %10s %10s %10s %10s %10s\n" "$n" "$C" "$per" "$solve" "$eigen" "$cons" "$jac" "$corr" "$rest"
done
echo "(solve includes eigen: the Jacobi eigen-decomposition of a level's A~ A~^T, or of the normal form A~^T A~ where m > n, used where the fast path does not apply)"
rm -rf "$out"
