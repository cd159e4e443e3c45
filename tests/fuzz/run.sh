#!/usr/bin/env bash
# Runs libFuzzer targets of a fuzz build for a bounded time each, one after another, and fails on
# the first crash, leak, sanitizer report or broken invariant. New inputs go to a scratch corpus
# in the build folder; crash inputs to <build>/fuzz-artifacts/<target>/ (keep them as tests in
# tests/fuzz/regressions/<target>/ once fixed).
#   tests/fuzz/run.sh [-t seconds] [-b build-fuzz] [target...]    (default: every target, 20 s)
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds=20
build=build-fuzz
while getopts "t:b:" opt; do
  case $opt in
    t) seconds=$OPTARG ;;
    b) build=$OPTARG ;;
    *) exit 2 ;;
  esac
done
shift $((OPTIND - 1))
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(rsm1 net pcap cgi610_serial can cannelloni rig_yaml map_yaml map_tile segmenter)
fi

status=0
for t in "${targets[@]}"; do
  bin="$build/tests/fuzz/pitseg_fuzz_$t"
  if [ ! -x "$bin" ]; then
    echo "fuzz: $bin missing (cmake --preset fuzz && cmake --build --preset fuzz)" >&2
    exit 2
  fi
  work="$build/fuzz-work/$t"
  artifacts="$build/fuzz-artifacts/$t"
  mkdir -p "$work" "$artifacts"
  dict=()
  if [ -f "tests/fuzz/dict/$t.dict" ]; then dict=(-dict="tests/fuzz/dict/$t.dict"); fi
  log="$build/fuzz-artifacts/$t.log"
  set +e
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "$bin" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$artifacts/" "${dict[@]}" \
    "$work" "tests/fuzz/corpus/$t" "tests/fuzz/regressions/$t" > "$log" 2>&1
  rc=$?
  set -e
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  cov=$(grep -oE 'cov: [0-9]+' "$log" | tail -1 || true)
  if [ $rc -ne 0 ]; then
    echo "fuzz: $t FAILED after ${execs:-?} executions (rc $rc); log $log:" >&2
    grep -E 'ERROR|runtime error|invariant|SUMMARY|Test unit written' "$log" | head -20 >&2
    status=1
    break
  fi
  echo "fuzz: $t ok: ${execs:-?} executions in ${seconds} s (${cov:-cov ?})"
done
exit $status
