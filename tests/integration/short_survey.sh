# Sourced by the integration scripts: short_survey <pitseg> <source dir> <out> simulates 3 s of
# straight_haul into <out> (survey/ and live/, emptied first) and builds the map from the survey
# into <out>/map; any further arguments go to `map build`, whose output is kept in
# <out>/map_build.txt.
short_survey() {
  local pitseg=$1 src=$2 out=$3
  shift 3
  rm -rf "$out"
  mkdir -p "$out"
  "$pitseg" sim "$src/config/scenarios/straight_haul.yaml" --rig "$src/config/rig.yaml" --out "$out" \
    --duration 3 --no-progress > /dev/null
  "$pitseg" map build --survey "$out/survey" --out "$out/map" "$@" > "$out/map_build.txt"
}
