#!/usr/bin/env bash
# `pitseg run --config pitsegd.yaml` labels a recording with the daemon's segmentation settings:
# the shipped file (the defaults) gives byte-identical labels to no file, and a changed setting
# (a shorter ROI window ahead) changes them; --report-csv writes one row per frame that agrees
# with frames.csv. A short simulated drive (straight_haul, 3 s).
#   tests/integration/run_config.sh <pitseg> <source dir> <scratch dir>
set -euo pipefail
pitseg=$1
src=$2
out=$3
. "$(dirname "$0")/short_survey.sh"
short_survey "$pitseg" "$src" "$out"
"$pitseg" run "$out/live" --map "$out/map" --out "$out/plain" --report-csv "$out/report.csv" --quiet > /dev/null
"$pitseg" run "$out/live" --map "$out/map" --out "$out/shipped" --config "$src/config/pitsegd.yaml" --quiet > /dev/null
sed 's/^\(    roi_ahead_m:\) *[0-9.]*/\1 10.0/' "$src/config/pitsegd.yaml" > "$out/narrow.yaml"
grep -q "roi_ahead_m: 10.0" "$out/narrow.yaml" || { echo "FAIL: could not edit roi_ahead_m"; exit 1; }
"$pitseg" run "$out/live" --map "$out/map" --out "$out/narrow" --config "$out/narrow.yaml" --quiet > /dev/null
n=$(ls "$out/plain"/*.label | wc -l)
[ "$n" -gt 0 ] || { echo "FAIL: no label files"; exit 1; }
mapped=$(awk -F, 'NR > 1 && $5 == 0' "$out/plain/frames.csv" | wc -l)
[ "$mapped" -gt 0 ] || { echo "FAIL: no frame labelled with the map (the test would not see the ROI)"; exit 1; }
for f in "$out/plain"/*.label; do
  cmp -s "$f" "$out/shipped/$(basename "$f")" || { echo "FAIL: $(basename "$f") differs with the shipped config"; exit 1; }
done
# The report: a row per frame, every row as wide as the header, the same frames and fallback
# decisions as frames.csv, and a registration result on the registered frames.
rows=$(($(wc -l < "$out/report.csv") - 1))
[ "$rows" -eq "$n" ] || { echo "FAIL: report.csv has $rows rows for $n frames"; exit 1; }
awk -F, 'NR == 1 { w = NF } NF != w { print "FAIL: report.csv line " NR " has " NF " fields, the header " w; bad = 1 }
         END { exit bad }' "$out/report.csv"
paste -d, <(awk -F, 'NR > 1 { print $1 "," ($5 != 0) }' "$out/plain/frames.csv") \
          <(awk -F, 'NR > 1 { print $1 "," ($3 != "none") }' "$out/report.csv") |
  awk -F, '$1 != $3 || $2 != $4 { print "FAIL: frame " $1 ": frames.csv and report.csv disagree"; bad = 1 } END { exit bad }'
reg=$(awk -F, 'NR > 1 && $4 == "ok" && $12 > 0 && $14 > 0 && $14 < 0.2' "$out/report.csv" | wc -l)
[ "$reg" -eq "$mapped" ] || { echo "FAIL: $reg of $mapped map-labelled frames report a registration fit"; exit 1; }
changed=0
for f in "$out/plain"/*.label; do
  cmp -s "$f" "$out/narrow/$(basename "$f")" || changed=$((changed + 1))
done
[ "$changed" -gt 0 ] || { echo "FAIL: roi_ahead_m 10 changed no frame's labels"; exit 1; }
echo "PASS: $n frames ($mapped with the map) identical with the shipped config; $changed of $n differ with roi_ahead_m 10; report.csv agrees"
