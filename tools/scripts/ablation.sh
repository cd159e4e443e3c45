#!/usr/bin/env bash
# The paper's Table 1 on a recording: background subtraction alone, + ROI, + registration, all
# three (plus the map-free fallback alone), each scored with pitseg eval.
#   tools/scripts/ablation.sh RUN_DIR MAP_DIR [OUT_DIR]
# RUN_DIR is a recording with truth/ (pitseg sim's live/), MAP_DIR its map (pitseg map build).
set -euo pipefail
run=${1:?usage: ablation.sh RUN_DIR MAP_DIR [OUT_DIR]}
map=${2:?usage: ablation.sh RUN_DIR MAP_DIR [OUT_DIR]}
out=${3:-$(mktemp -d)}
pitseg=${PITSEG:-$(dirname "$0")/../../build/tools/pitseg}
mkdir -p "$out"

configs=(
  "bs|background subtraction|--no-roi --no-registration"
  "bs_roi|+ ROI|--no-registration"
  "bs_reg|+ registration|--no-roi"
  "all|ROI + registration + BS|"
  "fallback|map-free fallback only|--fallback-only"
)
printf '| %-26s | %7s | %7s | %7s | %7s | %9s | %9s |\n' "configuration" "A R_TP%" "A R_FP%" "B R_TP%" "B R_FP%" "median ms" "p99 ms"
printf '|%s|\n' "----------------------------|---------|---------|---------|---------|-----------|-----------"
for c in "${configs[@]}"; do
  IFS='|' read -r key name flags <<<"$c"
  # shellcheck disable=SC2086
  "$pitseg" run "$run" --map "$map" --out "$out/$key" --quiet $flags > "$out/$key.run.txt"
  "$pitseg" eval --pred "$out/$key" --recording "$run" --csv "$out/$key.eval.csv" > "$out/$key.eval.txt"
  a=$(awk -F, '$1=="A" && $2=="pooled" {printf "%.2f %.2f", $12*100, $13*100}' "$out/$key.eval.csv")
  b=$(awk -F, '$1=="B" && $2=="pooled" {printf "%.2f %.2f", $12*100, $13*100}' "$out/$key.eval.csv")
  t=$(awk '$1=="total" {print $2, $3}' "$out/$key.run.txt")
  read -r art arf <<<"$a"
  read -r brt brf <<<"$b"
  read -r tmed tp99 <<<"$t"
  printf '| %-26s | %7s | %7s | %7s | %7s | %9s | %9s |\n' "$name" "$art" "$arf" "$brt" "$brf" "$tmed" "$tp99"
done
echo
echo "outputs in $out"
