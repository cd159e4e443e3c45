#!/usr/bin/env bash
# Accelerated soak of pitsegd: a 10 s recording of a truck on a mapped haul road, replayed in a
# loop at <speed>x for <duration> seconds, with a consumer on shared memory. Samples the daemon's
# memory (VmRSS) every few seconds and reports: frames received / published / skipped / dropped,
# deadline misses, latency, and RSS after warm-up vs at the end.
# The daemon runs with the real-time settings a truck would use (SCHED_FIFO for its threads; they
# fail softly with a warning where not permitted): on a shared 2-core machine they are what keeps
# other processes from stretching the core loop.
# Passes when no frame was lost (skipped + dropped = 0) and RSS grew by less than 2 MiB after the
# warm-up (10 % of the run, at least two passes of the route).
#   tests/e2e/soak.sh <build dir> [duration_s=600] [speed=4]
set -euo pipefail
build=$(cd "${1:?usage: soak.sh <build dir> [duration_s] [speed]}" && pwd)
duration=${2:-600}
speed=${3:-4}
work=$(mktemp -d "${TMPDIR:-/tmp}/pitseg_soak.XXXXXX")
trap 'kill "${daemon_pid:-0}" "${echo_pid:-0}" 2>/dev/null || true; rm -rf "$work"' EXIT
shm="/pitseg_soak_$$"

route_frames=100  # the recording: 100 frames, 10 s of driving
"$build/tests/e2e/pitseg_test_recording" "$work/rec" "$route_frames" 5 0 >/dev/null
"$build/tools/pitseg" map build --survey "$work/rec" --out "$work/map" >/dev/null

"$build/daemon/pitsegd" --replay "$work/rec" --set map="$work/map" --set replay.loop=true \
  --set replay.exit_at_end=false --set replay.speed="$speed" --set output.shm.name="$shm" \
  --set output.udp.port=$((20000 + $$ % 20000)) --duration "$duration" --summary \
  --set realtime.core.priority=50 --set realtime.publish.priority=49 --set realtime.lidar.priority=48 \
  --set realtime.nav.priority=47 \
  >"$work/summary.txt" 2>"$work/daemon.log" &
daemon_pid=$!
"$build/tools/pitseg" echo --shm "$shm" --duration "$duration" --quiet >"$work/echo.txt" 2>&1 &
echo_pid=$!

rss() { awk '/^VmRSS:/ {print $2}' "/proc/$daemon_pid/status" 2>/dev/null || echo 0; }
step=$(( duration >= 60 ? 10 : 2 ))
# Warm-up: 10 % of the run, and at least two passes of the route (every tile it needs loaded,
# evicted and loaded again: the allocator's footprint for the route is reached then).
two_passes=$(awk -v f="$route_frames" -v s="$speed" 'BEGIN { printf "%d", (2 * f / 10 / s) + 0.999 }')
warm_at=$(( duration / 10 > step ? duration / 10 : step ))
[ "$two_passes" -gt "$warm_at" ] && warm_at=$(( (two_passes + step - 1) / step * step ))
t=0; rss_warm=0; rss_max=0; rss_last=0
: >"$work/rss.txt"
while kill -0 "$daemon_pid" 2>/dev/null; do
  sleep "$step"; t=$((t + step))
  r=$(rss); [ "$r" = 0 ] && break
  echo "$t $r" >>"$work/rss.txt"
  rss_last=$r
  [ "$r" -gt "$rss_max" ] && rss_max=$r
  if [ "$rss_warm" = 0 ] && [ "$t" -ge "$warm_at" ]; then rss_warm=$r; fi
done
wait "$daemon_pid" || { echo "soak: pitsegd failed"; cat "$work/daemon.log"; exit 1; }
wait "$echo_pid" || true

cat "$work/summary.txt"
grep -E "^total|^reader|^daemon" "$work/echo.txt" | sed 's/^/echo: /'
read -r received published skipped dropped <<<"$(awk '/^frames received/ {print $3, $5, $7, $9}' "$work/summary.txt")"
misses=$(awk '/^deadline misses/ {gsub(",", "", $3); print $3}' "$work/summary.txt")
growth=$(( rss_last - rss_warm ))
echo "soak: ${duration} s at ${speed}x: frames received $received, published $published, skipped $skipped," \
     "dropped $dropped, deadline misses $misses"
echo "soak: RSS after warm-up (${warm_at} s) ${rss_warm} KiB, at the end ${rss_last} KiB (growth ${growth} KiB), max ${rss_max} KiB"
echo "soak: RSS samples (s KiB): $(tr '\n' ' ' <"$work/rss.txt")"
status=0
if [ "$((skipped + dropped))" -ne 0 ]; then echo "soak: FAIL: frames lost"; status=1; fi
if [ "$growth" -ge 2048 ]; then echo "soak: FAIL: memory grew"; status=1; fi
[ "$received" -gt 0 ] || { echo "soak: FAIL: no frames"; status=1; }
[ "$status" = 0 ] && echo "soak: PASS"
exit "$status"
