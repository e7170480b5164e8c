#!/usr/bin/env bash
# Cost of one summary-only sweep row against the C yardstick's 4 s run, measured in one go and
# interleaved (the machine is shared: compare the ratios, not the times):
#   gcc -O2 -o /tmp/twotrack_proxy ../shared/bench/twotrack_proxy.c -lm -lpthread
#   cargo build --release -p evdyn-cli && bash benches/sweep_row.sh [/tmp/twotrack_proxy] [rounds] [rtol]
# Each round: the C program's single-run minimum over 300 repeats, then the 402-row brake-RL
# torque sweep (issue 8) with RK45 and with RK4, 3 times each; per row the minimum wall time
# (the sweep's own line) and CPU time (user + sys, /usr/bin/time) over the 3.
set -u
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
C="${1:-/tmp/twotrack_proxy}"; ROUNDS="${2:-3}"; RTOL="${3:-1e-6}"
B="${CARGO_TARGET_DIR:-$ROOT/target}/release/evdyn"
OUT="$(mktemp -d)"
SW="--fault brake --wheels RL --torque 50..300:0.625 --record summary --jobs 1"
for i in $(seq "$ROUNDS"); do
  c=$("$C" 300 2 | grep 'single run' | sed -E 's/.*wall min ([0-9.]+) ms.*/\1/')
  for m in "rk45 --rtol $RTOL" "rk4"; do
    bw=999; bc=999
    for _ in 1 2 3; do
      rm -rf "$OUT/x"
      out=$( { /usr/bin/time -f "CPU %U %S" "$B" sweep $SW --integrator $m --out "$OUT/x"; } 2>&1 )
      line=$(echo "$out" | grep 'rows (')
      s=$(echo "$line" | sed -E 's/.* in ([0-9.]+) s.*/\1/'); rows=$(echo "$line" | awk '{print $1}')
      cpu=$(echo "$out" | grep '^CPU' | awk '{print $2 + $3}')
      bw=$(awk -v a="$bw" -v b="$s" -v n="$rows" 'BEGIN { x = b / n * 1e3; print (x < a ? x : a) }')
      bc=$(awk -v a="$bc" -v b="$cpu" -v n="$rows" 'BEGIN { x = b / n * 1e3; print (x < a ? x : a) }')
    done
    awk -v c="$c" -v w="$bw" -v u="$bc" -v m="$m" -v i="$i" \
      'BEGIN { printf "round %d: C %.3f ms | %-16s row wall %.3f ms (%.2fx C), cpu %.3f ms (%.2fx C)\n", i, c, m, w, w / c, u, u / c }'
  done
done
rm -rf "$OUT"
