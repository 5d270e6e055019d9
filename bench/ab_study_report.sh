#!/usr/bin/env bash
# "Scale in poses": a study's whole process without outputs (its pure compute), with --json and
# with --json --report, on BEFORE then AFTER, alternately, ROUNDS rounds (2 unless set), in a
# temporary folder. One line per run: the load average, CPU (user + system) and wall seconds,
# peak memory (/usr/bin/time), and the whole / compute ratio against the same executable's
# run without outputs in that round.
#   bench/ab_study_report.sh /path/to/old/zbar build/cli/zbar 10000 50x50
set -euo pipefail
before=$(realpath "$1") after=$(realpath "$2") samples=$3 grid=$4
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cd "$dir"
run() {  # label, executable, arguments...: prints "cpu wall" on fd 3 and the line on stdout
  local label=$1 exe=$2
  shift 2
  /usr/bin/time -f '%U %S %e %M' -o t.txt "$exe" study --samples "$samples" --grid "$grid" "$@" >/dev/null
  read -r user sys wall kb <t.txt
  cpu=$(echo "$user + $sys" | bc)
  printf '%s  %-6s %-22s CPU %6.2f s  wall %6.2f s  peak %5d MB' "$(cut -d' ' -f1-3 /proc/loadavg)" "$label" "$*" "$cpu" "$wall" $((kb / 1024))
}
for r in $(seq "${ROUNDS:-2}"); do
  for which in before after; do
    exe=$before
    [ "$which" = after ] && exe=$after
    run "$which" "$exe"; echo
    c0=$cpu w0=$wall
    for outputs in "--json s.json" "--json s.json --report r --no-pdf"; do
      # shellcheck disable=SC2086  # the outputs are several words on purpose
      run "$which" "$exe" $outputs
      # /usr/bin/time has 10 ms steps: a study of a few poses has no measurable compute to divide by.
      ratio() { if [ "$(echo "$2 > 0.05" | bc)" = 1 ]; then printf '%.2f' "$(echo "$1 / $2" | bc -l)"; else printf -- '-'; fi; }
      printf '  JSON %4d MB  whole/compute CPU %s wall %s\n' $(( $(stat -c %s s.json) / 1048576 )) "$(ratio "$cpu" "$c0")" "$(ratio "$wall" "$w0")"
    done
  done
done
