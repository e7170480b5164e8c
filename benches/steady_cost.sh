#!/usr/bin/env bash
# Cost of the initial steady state (docs/model.md §8.0) of a feasible and of an infeasible operating
# point: right-hand-side calls (counted by a tire wrapper in examples/steady_cost.rs) and
# callgrind instruction counts of the whole process (the machine is shared: no wall time).
#   bash benches/steady_cost.sh
# Points: the paper cornering (mu 1.0, 13.9 m/s, 74 deg; trim), the issue-8 row mu 0.3, 20 m/s,
# 74 deg (trim fails; the pre-roll approaches its equilibrium, taken after 80 s) and mu 1.0,
# 24 m/s, 74 deg (no steady state, decided by the scout of docs/model.md §8.0).
set -eu
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
T="${CARGO_TARGET_DIR:-$ROOT/target}"
cargo build --quiet --release -p evdyn-benches --example steady_cost
B="$T/release/examples/steady_cost"
"$B"
for p in "1.0 13.9 74" "0.3 20 74" "1.0 24 74"; do
  out=$(mktemp)
  # shellcheck disable=SC2086
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$B" $p 2>"$out" >/dev/null
  ir=$(grep -E 'Collected' "$out" | awk '{print $NF}')
  echo "callgrind $p: $ir instructions (process total, incl. the limit-guess trim)"
  rm -f "$out"
done
