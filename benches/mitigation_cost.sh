#!/usr/bin/env bash
# Cost of a mitigated run against an unmitigated one, measured through the sweep as users run
# it (docs/model.md §14; issue goal: at most 1.2x), in callgrind instruction counts of the
# whole release CLI (deterministic on a shared machine). One faulty row's cost is the
# difference between two sweeps that differ by that row:
#   none row   = (--torque 250,255 --mitigation none) - (--torque 255 --mitigation none)
#   yaw row    = (--torque 255 --mitigation none,yaw) - (--torque 255 --mitigation none)
# (the yaw row's unmitigated counterpart is the group's none row, computed anyway).
#   benches/mitigation_cost.sh [rk4|rk45 ...]
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p evdyn-cli
B="${CARGO_TARGET_DIR:-target}/release/evdyn"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
cnt() {
  valgrind --tool=callgrind --callgrind-out-file="$TMP/cg.out" "$@" >/dev/null 2>"$TMP/cg.err"
  grep -E "^summary|^totals" "$TMP/cg.out" | head -1 | awk '{print $2}'
}
for integ in "${@:-rk4 rk45}"; do
  for i in $integ; do
    A=(sweep driver/straight_100 --fault brake --wheels RL --record summary --jobs 1 --integrator "$i")
    a=$(cnt "$B" "${A[@]}" --torque 255 --mitigation none --out "$TMP/a")
    b=$(cnt "$B" "${A[@]}" --torque 250,255 --mitigation none --out "$TMP/b")
    c=$(cnt "$B" "${A[@]}" --torque 255 --mitigation none,yaw --out "$TMP/c")
    d=$(cnt "$B" "${A[@]}" --torque 255 --mitigation none,mirror --out "$TMP/d")
    awk -v i="$i" -v a="$a" -v b="$b" -v c="$c" -v d="$d" 'BEGIN {
      printf "%-5s none row %12d  yaw row %12d (%.3fx)  mirror row %12d (%.3fx)\n", i, b-a, c-a, (c-a)/(b-a), d-a, (d-a)/(b-a) }'
  done
done
