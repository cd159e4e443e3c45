#!/usr/bin/env bash
# The map builder on a short simulated survey (straight_haul, 3 s): pitseg sim -> pitseg map build
# -> pitseg map score against the simulator's truth. Guards the map's quality, not a tuned figure:
# cells right >= 99 % (also with the cells left undecided counted as wrong), boundary points
# within 1 m of >= 85 % of the true road edge (75 % before the builder closed gaps in its
# boundary lines; 89 % after), boundary error median <= 0.3 m, and from the true edge to the nearest
# boundary point median <= 0.4 m (0.30 m when this was written). The map is built with --score-truth:
# map points and cells right >= 99 % by the survey points' truth, every frame's truth found. (That
# --score-truth leaves the tiles byte for byte as they are is the unit test's:
# MapBuilder.TheTruthScoreJudgesEachPointAndCellByTheSurveyPointsInIt.)
#   tests/integration/map_quality.sh <pitseg> <source dir> <scratch dir>
set -euo pipefail
pitseg=$1
src=$2
out=$3
. "$(dirname "$0")/short_survey.sh"
short_survey "$pitseg" "$src" "$out" --score-truth
score=$("$pitseg" map score "$out/map" --truth "$out/survey/truth")
echo "$score"
cells=$(echo "$score" | sed -n 's/^  cells right \([0-9.]*\) %.*/\1/p')
strict=$(echo "$score" | sed -n 's/^  undecided .*counted as wrong, cells right \([0-9.]*\) %.*/\1/p')
median=$(echo "$score" | sed -n 's/.*boundary error median \([0-9.]*\) m.*/\1/p')
covered=$(echo "$score" | sed -n 's/.*true edge covered \([0-9.]*\) %.*/\1/p')
back=$(echo "$score" | sed -n 's/.*to the nearest boundary point: median \([0-9.]*\) m.*/\1/p')
[ -n "$cells" ] && [ -n "$strict" ] && [ -n "$median" ] && [ -n "$covered" ] && [ -n "$back" ] ||
  { echo "FAIL: could not read the score"; exit 1; }
awk -v c="$cells" -v u="$strict" -v m="$median" -v e="$covered" -v b="$back" 'BEGIN {
  bad = 0
  if (c < 99.0) { print "FAIL: cells right " c " % < 99 %"; bad = 1 }
  if (u < 99.0) { print "FAIL: cells right with the undecided counted as wrong " u " % < 99 %"; bad = 1 }
  if (e < 85.0) { print "FAIL: true road edge covered " e " % < 85 % (gaps in the boundary lines)"; bad = 1 }
  if (m > 0.3) { print "FAIL: boundary error median " m " m > 0.3 m"; bad = 1 }
  if (b > 0.4) { print "FAIL: from the true edge to the nearest boundary point, median " b " m > 0.4 m"; bad = 1 }
  exit bad }'
echo "PASS: cells right $cells % ($strict % with the undecided counted as wrong), edge covered $covered %, boundary median $median m (from the true edge $back m)"

line=$(grep "against the survey points' truth" "$out/map_build.txt") ||
  { echo "FAIL: --score-truth printed no score"; cat "$out/map_build.txt"; exit 1; }
echo "$line"
frames=$(echo "$line" | sed -n 's/.*(truth for \([0-9]*\) of \([0-9]*\) frames).*/\1 \2/p')
[ -n "$frames" ] && [ "$(echo "$frames" | cut -d' ' -f1)" = "$(echo "$frames" | cut -d' ' -f2)" ] ||
  { echo "FAIL: not every survey frame found its truth ($frames)"; exit 1; }
points=$(echo "$line" | sed -n 's/.*map points right \([0-9.]*\) %.*/\1/p')
tcells=$(echo "$line" | sed -n 's/.*; cells right \([0-9.]*\) %.*/\1/p')
[ -n "$points" ] && [ -n "$tcells" ] || { echo "FAIL: could not read the truth score"; exit 1; }
awk -v p="$points" -v c="$tcells" 'BEGIN {
  bad = 0
  if (p < 99.0) { print "FAIL: map points right " p " % < 99 %"; bad = 1 }
  if (c < 99.0) { print "FAIL: cells right by the survey points truth " c " % < 99 %"; bad = 1 }
  exit bad }'
echo "PASS: by the survey points' truth, map points right $points %, cells right $tcells %"
