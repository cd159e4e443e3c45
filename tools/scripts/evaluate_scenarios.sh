#!/usr/bin/env bash
# Every scenario end to end: simulate (survey + live), build the map from the survey, score the
# map, replay the live drive through the core, score the labels. Prints one summary table.
#   tools/scripts/evaluate_scenarios.sh [OUT_DIR] [DURATION_S] [scenario.yaml ...]
# SEED=N simulates every scenario with master seed N instead of its own: the same layout with
# the world's random features (edge wander, roughness, potholes, scattered rocks) and all noise
# drawn again (docs/simulator.md). Check a change on a few seeds, not only on the scenarios'
# own: seeds 7, 101 and 202 showed map-building defects the four own drives hardly showed.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
out=${1:-/tmp/pitseg_scenarios}
duration=${2:-30}
shift 2 || true
scenarios=("$@")
[ ${#scenarios[@]} -gt 0 ] || scenarios=("$here"/config/scenarios/*.yaml)
pitseg=${PITSEG:-$here/build/tools/pitseg}
mkdir -p "$out"
summary=()
for sc in "${scenarios[@]}"; do
  name=$(basename "$sc" .yaml)
  dir="$out/$name"
  echo "=== $name"
  if [ "${SKIP_SIM:-0}" != 1 ] || [ ! -d "$dir/live" ]; then   # SKIP_SIM=1 reuses recordings
    "$pitseg" sim "$sc" --out "$dir" --duration "$duration" ${SEED:+--seed "$SEED"} --no-progress > "$dir.sim.txt"
  fi
  "$pitseg" map build --survey "$dir/survey" --out "$dir/map" --force > "$dir.map.txt"
  "$pitseg" map score "$dir/map" --truth "$dir/survey/truth" > "$dir.score.txt"
  "$pitseg" run "$dir/live" --map "$dir/map" --out "$dir/labels" --quiet > "$dir.run.txt"
  "$pitseg" eval --pred "$dir/labels" --recording "$dir/live" --csv "$dir.eval.csv" > "$dir.eval.txt"
  cells=$(sed -n 's/^  cells right \([0-9.]*\) %.*/\1/p' "$dir.score.txt")
  undecided=$(sed -n 's/^  undecided \([0-9]*\) .*/\1/p' "$dir.score.txt")
  bnd=$(sed -n 's/.*boundary error median \([0-9.]*\) m, p95 \([0-9.]*\) m.*/\1 \2/p' "$dir.score.txt")
  a=$(awk -F, '$1=="A" && $2=="pooled" {printf "%.2f %.2f", $12*100, $13*100}' "$dir.eval.csv")
  b=$(awk -F, '$1=="B" && $2=="pooled" {printf "%.2f %.2f", $12*100, $13*100}' "$dir.eval.csv")
  t=$(awk '$1=="total" {print $2, $3}' "$dir.run.txt")
  fb=$(grep -c "fallback:" "$dir.run.txt" || true)
  summary+=("$(printf '| %-18s | %8s | %9s | %11s | %7s | %7s | %7s | %7s | %9s |' "$name" "$cells" "$undecided" "$bnd" \
    $(echo "$a") $(echo "$b") "$(echo "$t" | cut -d' ' -f1)")")
done
echo
printf '| %-18s | %8s | %9s | %11s | %7s | %7s | %7s | %7s | %9s |\n' scenario "map ok%" "undecided" "bnd med/p95" \
  "A R_TP%" "A R_FP%" "B R_TP%" "B R_FP%" "median ms"
printf '|%s|\n' "--------------------|----------|-----------|-------------|---------|---------|---------|---------|-----------"
printf '%s\n' "${summary[@]}"
echo
echo "details in $out/*.txt"
