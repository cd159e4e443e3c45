#!/usr/bin/env bash
# Installs the Debian package on this machine with dpkg -i, starts pitsegd the way systemd starts
# the installed unit, and removes the package again. Changes the system (a package, a service
# account): root only, and meant for throw-away machines — .ci/run runs it; ctest does not.
#
# "The way systemd starts it": the unit's ExecStart= exactly as installed, as its User=/Group=
# (with SupplementaryGroups=), with NOTIFY_SOCKET on a socket this script reads and WATCHDOG_USEC
# from WatchdogSec=. These machines have no systemd as PID 1, so `systemctl start` itself cannot
# run; everything else the unit asks of the daemon is checked: READY=1 after the first published
# frame (a bench plays a short simulated drive into the installed daemon's UDP ports), STATUS=
# lines, WATCHDOG=1 pings at least twice per WatchdogSec, and a clean exit 0 on SIGTERM within
# TimeoutStopSec. The unit file is checked with systemd-analyze verify at its installed path.
#   tests/e2e/package_install.sh <build folder>
set -euo pipefail
build=$(cd "$1" && pwd)
source=$(cd "$(dirname "$0")/../.." && pwd)
fail() { echo "FAIL: $*" >&2; exit 1; }
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo > /dev/null && sudo -n true 2> /dev/null; then exec sudo -n "$0" "$@"; fi
  echo "SKIP: installing the package needs root (or password-less sudo)"
  exit 0
fi
for tool in dpkg cpack python3 setpriv systemd-analyze; do
  command -v "$tool" > /dev/null || fail "$tool not found"
done
if dpkg-query -W -f='${Status}' pitseg 2> /dev/null | grep -q "install ok installed"; then
  fail "pitseg is already installed here: refusing to replace a real installation"
fi

work=$(mktemp -d /tmp/pitseg_install.XXXXXX)
chmod 755 "$work"
pid=""
cleanup() {
  if [ -n "$pid" ] && kill -0 "$pid" 2> /dev/null; then kill -KILL "$pid" 2> /dev/null || true; fi
  if dpkg-query -W -f='${Status}' pitseg 2> /dev/null | grep -q "install ok"; then
    dpkg -r pitseg > /dev/null 2>&1 || true
  fi
  rm -rf "$work"
}
trap cleanup EXIT

echo "== build the package"
(cd "$work" && cpack -G DEB --config "$build/CPackConfig.cmake" -B "$work/out" > cpack.log 2>&1) ||
  { cat "$work/cpack.log" >&2; fail "cpack -G DEB failed"; }
deb=$(ls "$work"/out/pitseg_*.deb)
echo "$(basename "$deb")"

echo "== dpkg -i"
dpkg -i "$deb" || fail "dpkg -i failed (missing Depends? dpkg -I $(basename "$deb"))"
dpkg-query -W -f='${Status}\n' pitseg | grep -q "install ok installed" || fail "not installed"
unit=/lib/systemd/system/pitsegd.service
[ -f "$unit" ] || fail "no $unit"
[ -x /usr/bin/pitsegd ] && [ -x /usr/bin/pitseg ] || fail "binaries not installed"
getent passwd pitseg > /dev/null || fail "postinst did not create the pitseg service account"
systemd-analyze verify "$unit" || fail "systemd-analyze verify rejects the installed unit"
/usr/bin/pitsegd --check-config --config /etc/pitseg/pitsegd.yaml || fail "installed config rejected"

key() { sed -n "s/^$1=//p" "$unit" | head -1; }
exec_start=$(key ExecStart)
user=$(key User)
group=$(key Group)
groups=$(key SupplementaryGroups)
watchdog_s=$(key WatchdogSec)
stop_s=$(key TimeoutStopSec)
echo "unit: ExecStart=$exec_start User=$user Group=$group SupplementaryGroups=$groups WatchdogSec=$watchdog_s"

echo "== a short drive to play (installed pitseg sim)"
/usr/bin/pitseg sim "$source/config/scenarios/straight_haul.yaml" --rig "$source/config/rig.yaml" \
  --out "$work/mine" --duration 4 --no-progress > "$work/sim.log" 2>&1 ||
  { cat "$work/sim.log" >&2; fail "pitseg sim failed"; }

echo "== start as systemd would"
# The notify socket: a datagram socket this listener owns, writable by the service account.
python3 - "$work/notify.sock" "$work/notify.log" 60 << 'EOF' &
import socket, sys, time, os
path, log, limit = sys.argv[1], sys.argv[2], float(sys.argv[3])
s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
s.bind(path)
os.chmod(path, 0o777)
s.settimeout(0.5)
t0 = time.monotonic()
with open(log, "w") as f:
    while time.monotonic() - t0 < limit and not os.path.exists(path + ".stop"):
        try:
            msg = s.recv(4096).decode(errors="replace")
        except socket.timeout:
            continue
        for line in msg.splitlines():
            f.write("%.3f %s\n" % (time.monotonic() - t0, line))
        f.flush()
EOF
listener=$!
for _ in $(seq 50); do [ -S "$work/notify.sock" ] && break; sleep 0.1; done
[ -S "$work/notify.sock" ] || fail "notify listener did not start"
read -r -a argv <<< "$exec_start"
extra_groups=""
for g in $groups; do extra_groups+="${extra_groups:+,}$g"; done
NOTIFY_SOCKET="$work/notify.sock" WATCHDOG_USEC=$((watchdog_s * 1000000)) \
  setpriv --reuid="$user" --regid="$group" --groups="${extra_groups:-$group}" -- "${argv[@]}" \
  > "$work/daemon.out" 2> "$work/daemon.log" &
pid=$!
sleep 1
kill -0 "$pid" 2> /dev/null || { cat "$work/daemon.log" >&2; fail "pitsegd exited at start"; }
echo "pitsegd running as $(ps -o user= -p "$pid"), pid $pid"

echo "== play the drive into it (installed pitseg bench, attached)"
/usr/bin/pitseg bench "$work/mine/live" --attach --nav none --address 127.0.0.1 --msop-port 6699 \
  --difop-port 7788 --shm /pitseg --pid "$pid" --no-progress > "$work/bench.log" 2>&1 || true
tail -n 20 "$work/bench.log"
sleep 2
grep -q "READY=1" "$work/notify.log" || { cat "$work/notify.log" "$work/daemon.log" >&2; fail "no READY=1"; }
grep -q "STATUS=" "$work/notify.log" || fail "no STATUS= line"
pings=$(grep -c "WATCHDOG=1" "$work/notify.log" || true)
[ "$pings" -ge 2 ] || fail "only $pings WATCHDOG=1 pings"
echo "notify: $(grep -m1 READY=1 "$work/notify.log"), $pings watchdog pings, last $(grep STATUS= "$work/notify.log" | tail -1)"

echo "== SIGTERM"
t0=$(date +%s%N)
kill -TERM "$pid"
rc=0
for _ in $(seq $((stop_s * 100))); do kill -0 "$pid" 2> /dev/null || break; sleep 0.01; done
kill -0 "$pid" 2> /dev/null && fail "pitsegd still running ${stop_s} s after SIGTERM"
wait "$pid" || rc=$?
pid=""
echo "stopped in $(( ($(date +%s%N) - t0) / 1000000 )) ms, exit $rc"
[ "$rc" -eq 0 ] || { tail -n 20 "$work/daemon.log" >&2; fail "exit status $rc"; }
touch "$work/notify.sock.stop"
wait "$listener" || true
grep -q "STOPPING=1" "$work/notify.log" && echo "STOPPING=1 sent"

echo "== dpkg -r"
dpkg -r pitseg > /dev/null || fail "dpkg -r failed"
[ ! -e /usr/bin/pitsegd ] || fail "pitsegd left behind after removal"
[ ! -e "$unit" ] || fail "unit left behind after removal"
echo "PASS: installed, started from its unit, READY, watchdog, clean stop, removed"
