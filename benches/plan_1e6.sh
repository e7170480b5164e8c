#!/usr/bin/env bash
# Planning cost of large axes (issue 9 items 5-8): `--dry-run` expands and checks every value
# of the plan and runs one probe row. Wall and CPU time (user + sys, /usr/bin/time) and peak
# memory, minimum over 3 repeats; on a shared machine compare CPU times.
#   cargo build --release -p evdyn-cli && bash benches/plan_1e6.sh [evdyn binary]
# Cases: a 1e6-point mu axis alone (1e6 twin rows) and with a brake fault (2e6 rows); a
# 9e6-point range with a bad end (refused before expansion); a 100,000-bracket scenario file
# (refused before parsing).
set -u
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
B="${1:-${CARGO_TARGET_DIR:-$ROOT/target}/release/evdyn}"
T="$(mktemp -d)"
python3 -c "print('vehicle: ' + '[' * 100000 + ']' * 100000)" > "$T/deep.yaml"
measure() {
  local name="$1"; shift
  local bw=999 bc=999 mem=0
  for _ in 1 2 3; do
    /usr/bin/time -o "$T/time" -f "%e %U %S %M" "$B" "$@" > /dev/null 2>&1
    read -r w u s m < <(tail -n 1 "$T/time")
    bw=$(awk -v a="$bw" -v b="$w" 'BEGIN { print (b < a ? b : a) }')
    bc=$(awk -v a="$bc" -v b="$u" -v c="$s" 'BEGIN { x = b + c; print (x < a ? x : a) }')
    mem=$m
  done
  printf "%-34s wall %6.2f s  cpu %6.2f s  peak %6.0f MB\n" "$name" "$bw" "$bc" "$(awk -v m="$mem" 'BEGIN { print m / 1024 }')"
}
measure "mu 1e6 points, twins only" sweep --mu 0.01..1/1000000 --record summary --dry-run
measure "mu 1e6 points, brake RL" sweep --fault brake --wheels RL --mu 0.01..1/1000000 --record summary --dry-run
measure "mu 9e6 points, bad end (refused)" sweep --mu 0..1/9000000 --dry-run
measure "100,000 nested brackets (refused)" run "$T/deep.yaml"
rm -rf "$T"
