#!/usr/bin/env bash
# The HIL bench's fault table (docs/bench.md): simulates a short haul (pitseg sim), builds its
# map, then runs every fault of `pitseg bench` on its own fresh pitsegd and writes a markdown
# table (fault, expected behaviour, measured, pass/fail).
#   tools/scripts/fault_table.sh [build-dir] [out-dir] [seconds]     (defaults: build out/faults 20)
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build}
out=${2:-out/faults}
seconds=${3:-20}
pitseg=$build/tools/pitseg
mkdir -p "$out"
if [ ! -f "$out/mine/live/lidar.pcap" ]; then
  "$pitseg" sim config/scenarios/straight_haul.yaml --rig config/rig.yaml --out "$out/mine" --duration "$seconds" --no-progress
fi
if [ ! -f "$out/map/map.yaml" ]; then
  "$pitseg" map build --survey "$out/mine/survey" --out "$out/map"
fi
rc=0
"$pitseg" bench "$out/mine/live" --map "$out/map" --daemon "$build/daemon/pitsegd" --no-progress \
  --out "$out/runs" --fault-suite "$out/fault_table.md" --suite-at 6 --suite-for 4 || rc=$?
cat "$out/fault_table.md"
exit "$rc"
