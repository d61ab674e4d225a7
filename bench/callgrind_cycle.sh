#!/usr/bin/env bash
# Instructions per control cycle of itasc and of the peer stack, by callgrind (stable whatever
# the machine's load, unlike wall-clock medians). Counts what runs inside BM_itasc_Cycle and
# BM_peer_Cycle, without the recorded-state set-up (fig3()), and divides by the number of
# Controller::step / PeerStack::cycle calls.
# Usage: bench/callgrind_cycle.sh [BUILD_DIR]   (a Release build without -march=native)
set -euo pipefail
bin=${1:-build}/bin/itasc_bench
out=$(mktemp -d /tmp/itasc_callgrind.XXXXXX)
for bm in itasc peer; do
  valgrind --tool=callgrind --callgrind-out-file="$out/$bm.out" \
    "--toggle-collect=itasc::bench::(anonymous namespace)::BM_${bm}_Cycle(benchmark::State&)" \
    "--toggle-collect=itasc::bench::(anonymous namespace)::fig3()::{lambda()#1}::operator()() const [clone .constprop.0]" \
    "$bin" --benchmark_filter="BM_${bm}_Cycle\$" --benchmark_min_time=0.3 > /dev/null 2>&1
  callee=$([ $bm = itasc ] && echo "Controller::step" || echo "PeerStack::cycle")
  callgrind_annotate --tree=caller "$out/$bm.out" 2>/dev/null | grep -B1 -E "\*  .*$callee" |
    grep "< .*BM_${bm}_Cycle" |
    perl -ne 'if (/^\s*([\d,]+).*\(([\d,]+)x\)/) { ($i,$c)=($1,$2); $i=~s/,//g; $c=~s/,//g; $I+=$i; $C+=$c }
              END { printf "%-5s %6d cycles, %8.0f instructions per cycle\n", "'$bm'", $C, $I/$C }'
  if [ $bm = itasc ]; then  # where itasc's instructions go: inclusive counts per cycle
    calls=$(callgrind_annotate --tree=caller "$out/$bm.out" 2>/dev/null | grep -B1 -E "\*  .*$callee" |
      grep "< .*BM_${bm}_Cycle" | perl -ne 'if (/\(([\d,]+)x\)/) { ($c=$1)=~s/,//g; $C+=$c } END { print $C }')
    callgrind_annotate --inclusive=yes "$out/$bm.out" 2>/dev/null |
      grep -E "itasc::(LoopSet::(consistency|jacobians)|EstimationStage::correct|TaskRows::assemble)\(|VelocitySolver::solve|symmetricEigenWarm|invert6|itasc::forwardKinematics\(itasc::Robot " |
      perl -ne 'if (/^\s*([\d,]+)\s.*?itasc::(?:\(anonymous namespace\)::)?([\w:]+?)\(/) { my ($i, $n) = ($1, $2); $i =~ s/,//g; printf "      %-32s %7.0f per cycle\n", $n, $i/'"$calls"' }'
  fi
done
rm -rf "$out"
