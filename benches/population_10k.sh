#!/usr/bin/env bash
# The 10,000-driver population of docs/populations.md in one run: RK4 (the scenario's) and
# RK45 on 2 threads with /usr/bin/time (wall, user CPU, peak memory), the C proxy's single
# run before and after as the machine's speed (its per-run time is what to scale by when
# comparing with a measurement on another machine).
#   gcc -O2 -o /tmp/twotrack_proxy ../shared/bench/twotrack_proxy.c -lm -lpthread
#   cargo build --release -p evdyn-cli && bash benches/population_10k.sh [/tmp/twotrack_proxy] [N]
set -u
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
C="${1:-/tmp/twotrack_proxy}"
N="${2:-10000}"
OUT="$(mktemp -d)"
B="$ROOT/target/release/evdyn"
A="$ROOT/scenarios/driver/straight_100.yaml --fault brake --wheels RL --population $N --record summary --jobs 2"
"$C" 100 2 | grep "single run"
for m in rk4 rk45; do
  rm -rf "$OUT/p"
  printf '%s: ' $m
  /usr/bin/time -f '%e s wall, %U s user, %M KB peak' $B sweep $A --integrator $m --out "$OUT/p" 2>&1 \
    | grep -E " controllable = |rows \(| wall, " | tr '\n' ' '
  echo
  cp "$OUT/p/population.csv" "$OUT/$m.csv"
done
"$C" 100 2 | grep "single run"
cmp -s "$OUT/rk4.csv" "$OUT/rk45.csv" && echo "population.csv: RK45 equals RK4" || diff "$OUT/rk4.csv" "$OUT/rk45.csv"
rm -rf "$OUT"
