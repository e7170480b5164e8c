#!/usr/bin/env bash
# The instruction-count guard: deterministic workloads counted with valgrind's callgrind
# (wall time is too noisy on shared CI machines), checked against benches/instructions.baseline.
#
#   ./scripts/instructions.sh            measure, print the table, fail when a count grew > 3 %
#   ./scripts/instructions.sh --update   measure and rewrite the baseline (commit the file)
#
# Workloads: one right-hand side evaluation, one 4 s RK4 run (1 ms), one 4 s RK45 run
# (rtol 1e-6), the trim (the paper's brake-RL cornering case; benches/instructions.rs, only
# its guarded_* function counted), a 200-row summary-only sweep and a 20-run `--record all`
# sweep through the release CLI with --jobs 1 and the scenario's RK4 (whole process counted; the
# default integrator auto runs the rk45 code counted above). Counts depend on the
# toolchain and the machine's CPU features, so a baseline belongs to one kind of machine;
# EVDYN_INSTRUCTIONS_LIMIT_PCT overrides the 3 % limit.
set -euo pipefail
cd "$(dirname "$0")/.."
BASELINE=benches/instructions.baseline
LIMIT="${EVDYN_INSTRUCTIONS_LIMIT_PCT:-3}"
MODE=check
case "${1:-}" in
  --update) MODE=update ;;
  "") ;;
  *) echo "usage: $0 [--update]" >&2; exit 2 ;;
esac
if ! command -v valgrind >/dev/null 2>&1; then
  echo "instructions.sh: valgrind not found; install it (Debian: apt-get install valgrind)" >&2
  exit 2
fi
if [ "$MODE" = check ] && [ ! -f "$BASELINE" ]; then
  echo "instructions.sh: no $BASELINE; create it with $0 --update" >&2
  exit 2
fi

start=$SECONDS
cargo build --release -q -p evdyn-cli -p evdyn-benches --bins
BIN="${CARGO_TARGET_DIR:-target}/release"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT

# count NAME [callgrind options --] PROGRAM ARGS...: total instructions collected
count() {
  local name=$1; shift
  local opts=()
  while [ "$1" != "--" ]; do opts+=("$1"); shift; done
  shift
  if ! valgrind --tool=callgrind "${opts[@]}" --callgrind-out-file="$TMP/$name.cg" "$@" \
      >"$TMP/$name.out" 2>"$TMP/$name.err"; then
    echo "instructions.sh: $name failed:" >&2
    cat "$TMP/$name.err" >&2
    exit 2
  fi
  local n
  n=$(awk '/^(summary|totals):/ { print $2; exit }' "$TMP/$name.cg")
  if [ -z "$n" ] || [ "$n" = 0 ]; then
    echo "instructions.sh: $name: no instructions collected (see $TMP/$name.cg)" >&2
    exit 2
  fi
  echo "$name $n" >>"$TMP/now"
}

: >"$TMP/now"
for c in rhs rk4 rk45 trim; do
  count "$c" --toggle-collect='*guarded_*' -- "$BIN/evdyn-instructions" "$c"
done
count sweep_200_summary -- "$BIN/evdyn" sweep --fault brake --wheels RL,RR,FL,FR \
  --mu 0.7..1.0/10 --speed 10..14/4 --record summary --integrator scenario --jobs 1 --out "$TMP/s200"
count sweep_20_record_all -- "$BIN/evdyn" sweep --fault brake --wheels RL,RR,FL,FR \
  --mu 0.6..1.0/4 --record all --rate 100 --integrator scenario --jobs 1 --out "$TMP/s20"
rows=$(($(wc -l <"$TMP/s200/summary.csv") - 1)); files=$(ls "$TMP/s20/runs" | wc -l)
if [ "$rows" != 200 ] || [ "$files" != 20 ]; then
  echo "instructions.sh: expected 200 summary rows and 20 run files, got $rows and $files" >&2
  exit 2
fi

if [ "$MODE" = update ]; then
  {
    echo "# Instruction counts (callgrind) of the guarded workloads; written by ./scripts/instructions.sh --update."
    echo "# $(rustc --version)"
    cat "$TMP/now"
  } >"$BASELINE.tmp"
  mv "$BASELINE.tmp" "$BASELINE"
fi

fail=0
printf '%-22s %15s %15s %9s\n' workload baseline now change
while read -r name now; do
  base=$(awk -v n="$name" '$1 == n { print $2 }' "$BASELINE")
  if [ -z "$base" ]; then
    printf '%-22s %15s %15s %9s  <- not in the baseline (./scripts/instructions.sh --update)\n' "$name" - "$now" -
    fail=1
    continue
  fi
  pct=$(awk -v a="$base" -v b="$now" 'BEGIN { printf "%+.2f", (b - a) / a * 100 }')
  mark=""
  if awk -v p="$pct" -v l="$LIMIT" 'BEGIN { exit !(p > l) }'; then
    mark="  <- grew more than $LIMIT %"
    fail=1
  fi
  printf '%-22s %15s %15s %8s%%%s\n' "$name" "$base" "$now" "$pct" "$mark"
done <"$TMP/now"
echo "instruction counts measured in $((SECONDS - start)) s (build included)"
if [ "$fail" != 0 ]; then
  echo "instructions.sh: instruction counts grew beyond $LIMIT % (if intended: ./scripts/instructions.sh --update and commit $BASELINE)" >&2
  exit 1
fi
