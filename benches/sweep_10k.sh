#!/usr/bin/env bash
# Sweep performance in one run: 10,000-row evdyn sweeps (summary only on 1 and 2 threads,
# --record all, RK45) with /usr/bin/time -v for peak memory, and the plain C proxy's 1 and
# 2 thread sweep before and after, as the machine's usable parallelism.
#   gcc -O2 -o /tmp/twotrack_proxy ../shared/bench/twotrack_proxy.c -lm -lpthread
#   cargo build --release -p evdyn-cli && bash benches/sweep_10k.sh [/tmp/twotrack_proxy]
set -u
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
C="${1:-/tmp/twotrack_proxy}"
OUT="$(mktemp -d)"
A="--fault brake,ripple,open,stuck --wheels RL,RR,FL,FR --torque 100..300/3 --mu 0.7..1.0/5 --speed 10..14/5 --steer-deg 40..74/16"
B="$ROOT/target/release/evdyn"
"$C" 20 4000 | tail -2
for cfg in "summary 1" "summary 2" "all 2"; do set -- $cfg; rm -rf $OUT/bigx; /usr/bin/time -v $B sweep $A --record $1 --jobs $2 --rate 100 --out $OUT/bigx 2>&1 | grep -E "rows \(|Maximum resident" | tr '\n' ' '; echo; done
du -sh $OUT/bigx
rm -rf $OUT/bigx; /usr/bin/time -v $B sweep $A --record summary --jobs 2 --integrator rk45 --out $OUT/bigx 2>&1 | grep -E "rows \(|Maximum resident" | tr '\n' ' '; echo
rm -rf $OUT/bigs; /usr/bin/time -v $B sweep --fault brake --wheels RL,RR --mu 0.7..1.0/5 --speed 10..14/5 --steer-deg 40..74/4 --record summary --jobs 2 --out $OUT/bigs 2>&1 | grep -E "rows \(|Maximum resident" | tr '\n' ' '; echo
"$C" 20 4000 | tail -2
rm -rf "$OUT"
