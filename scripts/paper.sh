#!/usr/bin/env bash
# The main job on the bundled defaults: the paper's cornering cases (faultless, brake and
# ripple on RL and RR, open on RL), each with its faultless twin. Prints a summary table and
# writes time series (CSV) and metrics (JSON) to results/ (or the directory given).
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-results}"
cargo build --release -q -p evdyn-cli
bin=target/release/evdyn
mkdir -p "$out"
printf '%-18s %12s %12s %10s %10s %10s\n' scenario yaw_rate_1s dyaw_1s ay_1s beta_1s lat_dev_1s
for s in cornering brake_rl brake_rr ripple_rl ripple_rr open_rl; do
  "$bin" run "scenarios/paper/$s.yaml" --rate 100 --out "$out" --json |
    python3 -c 'import json,sys; m=json.load(sys.stdin)["metrics"]; print("%-18s %12.4f %12.4f %10.4f %10.4f %10.4f" % (sys.argv[1], m["yaw_rate_1s_deg_s"], m["dyaw_rate_1s_deg_s"], m["ay_1s_m_s2"], m["beta_1s_deg"], m["lat_dev_1s_m"]))' "paper/$s"
done
echo "files written to $out/"
