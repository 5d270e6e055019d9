#!/usr/bin/env bash
# Two zbar executables' whole-process CPU time on a shared machine: the same command line on
# BEFORE then AFTER, alternately, 3 rounds; each line is the load average and the mean
# task-clock of N runs (perf stat -r N; N=10 unless set).
#   bench/ab_process.sh /path/to/old/zbar build/cli/zbar study --samples 16 --grid 3x3 --json o.json
set -euo pipefail
before=$1 after=$2
shift 2
for r in 1 2 3; do
  for b in "$before" "$after"; do
    printf '%s  %s: ' "$(cut -d' ' -f1-3 /proc/loadavg)" "$b"
    perf stat -x, -e task-clock -r "${N:-10}" "$b" "$@" 2>&1 >/dev/null | awk -F, '/task-clock/{printf "%.2f ms CPU\n", $1}'
  done
done
