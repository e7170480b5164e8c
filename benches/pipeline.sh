#!/usr/bin/env bash
# Issue-8 scheduling measurements through the CLI, as users run it: user CPU and wall time
# of --jobs 1 and --jobs 2 on (1) a sweep with infeasible corners, (2) the README sweep with
# 61 s runs (3-row groups), (3) one group of 401 torques; then a 10,000-row summary-only
# sweep with infeasible corners on 1 and 2 threads beside the C yardstick's own 1 -> 2
# thread speed-up, in the same run. Optionally a second binary (e.g. an older build) is
# measured on the same sweeps for comparison.
#   gcc -O2 -o /tmp/twotrack_proxy ../shared/bench/twotrack_proxy.c -lm -lpthread
#   cargo build --release -p evdyn-cli && bash benches/pipeline.sh [/tmp/twotrack_proxy] [OTHER_EVDYN]
set -u
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
C="${1:-/tmp/twotrack_proxy}"
BINS=("$ROOT/target/release/evdyn")
[ -n "${2:-}" ] && BINS+=("$2")
OUT="$(mktemp -d)"
cat > "$OUT/long.yaml" <<'YAML'
base: {name: long, time: {start_s: -1.0, end_s: 60.0}}
axes: {fault: brake, wheels: "RL,RR", mu: 0.3..1.0}
YAML
S1="--fault brake --wheels RL,RR --mu 0.3..1.0:0.1 --torque 100..250:50 --speed 10..24:2"
S2="$OUT/long.yaml"
S3="--fault brake --wheels RL --torque 50..300:0.625"
S4="--fault brake,ripple,open,stuck --wheels RL,RR,FL,FR --torque 100..300/3 --mu 0.3..1.0/5 --speed 10..24/5 --steer-deg 40..74/16"
run() { # bin jobs args...
  local b=$1 j=$2; shift 2
  rm -rf "$OUT/x"
  /usr/bin/time -f "%U %S %e %M" -o "$OUT/t" "$b" sweep $* --record summary --jobs "$j" --out "$OUT/x" > "$OUT/o" 2>/dev/null
  local rows; rows=$(grep -oE "^[0-9]+ rows" "$OUT/o" | head -1)
  local u sy e m; read -r u sy e m < <(tail -1 "$OUT/t")
  printf "  jobs %s: user %6.2f s  wall %6.2f s  peak %5.1f MB  (%s)\n" "$j" "$u" "$e" "$(echo "$m/1024" | bc -l)" "$rows"
}
for b in "${BINS[@]}"; do
  echo "== $b"
  for s in S1 S2 S3 S4; do
    echo "$s: ${!s}"
    run "$b" 1 ${!s}
    run "$b" 2 ${!s}
  done
done
echo "== C yardstick: 2000 runs on 1 and 2 threads"
"$C" 3 2000 | tail -2
rm -rf "$OUT"
