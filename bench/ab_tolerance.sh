#!/usr/bin/env bash
# Two builds' bench_tolerance side by side on a shared machine: each benchmark runs on BEFORE
# then AFTER, alternately, twice; prints "name before/after wall/CPU" (median of 3 repetitions).
#   bench/ab_tolerance.sh /path/to/old/bench_tolerance build/bench/bench_tolerance
set -euo pipefail
before=$1 after=$2
A='--benchmark_min_time=0.3 --benchmark_repetitions=3 --benchmark_report_aggregates_only=true'
for b in 'BM_StudyMcBoreOnePose/400000/1/real_time$' 'BM_StudyMcBore/40000/1/real_time$' \
         'BM_StudyMcBore/200000/1/real_time$' 'BM_StudyMcBore/200000/2/real_time$' 'BM_StudyMcJoint/40000/1/real_time$' \
         'BM_StudyQmcBore/40000/1/real_time$' 'BM_StudyMcBoreNoRegression/40000/1/real_time$' \
         'BM_StudyMcBoreScalar/40000/1/real_time$' 'BM_StudyMcBoreRegressionAll/200000/1/real_time$' \
         'BM_StudyMcBoreOnePoseRegressionAll/400000/1/real_time$' 'BM_DrawBoreSample$' 'BM_DrawBoreSampleBatch$'; do
  line="$b"
  for r in 1 2; do
    for bt in "$before" "$after"; do
      line="$line $("$bt" --benchmark_filter="$b" $A 2>/dev/null | grep median | awk '{print $2 "/" $4}')"
    done
  done
  echo "$line"
done
