#!/usr/bin/env bash
# Peak memory of the longest run allowed (300 s, schema::MAX_RUN_DURATION_S) at
# 1 kHz with every time series written (issue 9 item 7): files are written while the run
# goes, so memory does not grow with the series. /usr/bin/time -v, through the CLI.
#   cargo build --release -p evdyn-cli && bash benches/long_run_memory.sh
set -eu
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
B="$ROOT/target/release/evdyn"
OUT="$(mktemp -d)"
sed 's/end_s: 3.0/end_s: 299.0/' "$ROOT/scenarios/paper/ripple_rl.yaml" > "$OUT/long.yaml"
peak() { /usr/bin/time -v "$@" 2>&1 >/dev/null | awk -F': ' '/Maximum resident/ {printf "%.0f MB", $2/1024}'; }
echo "sweep --record all (MCAP):  $(peak "$B" sweep "$OUT/long.yaml" --record all --out "$OUT/all")"
echo "sweep --record all (CSV):   $(peak "$B" sweep "$OUT/long.yaml" --record all --format csv --out "$OUT/csv")"
echo "sweep --record summary:     $(peak "$B" sweep "$OUT/long.yaml" --record summary --out "$OUT/sum")"
echo "run --out (CSV):            $(peak "$B" run "$OUT/long.yaml" --out "$OUT/run")"
du -sh "$OUT/all/runs" "$OUT/csv/runs" "$OUT/run" | sed 's/^/files: /'
rm -rf "$OUT"
