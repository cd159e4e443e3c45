#!/usr/bin/env bash
# The README's first command: installs what is missing, builds, and runs the main job: pitsegd
# replaying a simulated open-pit mine in real time, with the prior map built from a survey drive
# of the same mine, while `pitseg echo` shows what a consumer receives; then scores the labels
# against the simulator's truth (R_TP / R_FP) and draws one frame.
#   tools/demo.sh [scenario.yaml] [seconds]      (default: straight_haul, 15 s)
set -euo pipefail
cd "$(dirname "$0")/.."
scenario=${1:-config/scenarios/straight_haul.yaml}
seconds=${2:-15}
out=out/demo

tools/setup/install-deps.sh
cmake --preset default >/dev/null
cmake --build --preset default -j"$(nproc)" --target pitseg pitsegd
pitseg=build/tools/pitseg
pitsegd=build/daemon/pitsegd

if ! "$pitseg" sim --help >/dev/null 2>&1; then
  echo "demo: 'pitseg sim' is not in this build (the simulator has not landed on this branch);" >&2
  echo "demo: the demo needs a simulated mine and will not fake one." >&2
  exit 1
fi

rm -rf "$out"
mkdir -p "$out"
echo
echo "== 1. simulate the mine: a survey drive and a ${seconds} s live drive ($scenario)"
"$pitseg" sim "$scenario" --rig config/rig.yaml --out "$out/mine" --duration "$seconds" --no-progress
echo
echo "== 2. build the prior map from the survey drive"
"$pitseg" map build --survey "$out/mine/survey" --out "$out/map"
echo
echo "== 3. pitsegd replays the live drive in real time; pitseg echo subscribes to its shared memory"
shm="/pitseg_demo_$$"
"$pitseg" echo --shm "$shm" &
echo_pid=$!
trap 'kill "$echo_pid" 2>/dev/null || true' EXIT
"$pitsegd" --replay "$out/mine/live" --set map="$out/map" --set output.label_folder="$out/labels" \
  --set output.shm.name="$shm" --set output.udp.enabled=false --summary 2>"$out/pitsegd.log" \
  | grep -v -E '^ +[0-9]+- +[0-9]+ ms' || { cat "$out/pitsegd.log"; exit 1; }
sleep 0.5
kill -INT "$echo_pid" 2>/dev/null || true
wait "$echo_pid" 2>/dev/null || true
trap - EXIT
echo "(daemon log: $out/pitsegd.log)"
echo
echo "== 4. score the daemon's labels against the simulator's truth"
"$pitseg" eval --pred "$out/labels" --recording "$out/mine/live"
echo
frames=$(($(wc -l <"$out/labels/frames.csv") - 1))
frame=$((frames / 2))
echo "== 5. one frame, bird's-eye: $out/frame_${frame}.png"
"$pitseg" view --recording "$out/mine/live" --frame "$frame" --pred "$out/labels" -o "$out/frame_${frame}.png"
echo
echo "demo: done. Labels in $out/labels (NNNNNN.label, frames.csv), picture $out/frame_${frame}.png"
