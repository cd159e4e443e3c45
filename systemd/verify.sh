#!/usr/bin/env bash
# Checks the unit with systemd's own tools: `systemd-analyze verify` (syntax, directives) and
# `systemd-analyze security --offline=true` (exposure score). The unit names /usr/bin/pitsegd;
# verify needs the binary to exist, so a copy pointing at a built pitsegd is checked.
#   systemd/verify.sh [path/to/pitsegd] [path/to/pitsegd.service]
# (the second argument checks another copy of the unit, e.g. the one a package installed)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin=${1:-/usr/bin/pitsegd}
unit=${2:-$here/pitsegd.service}
[ -f "$unit" ] || { echo "verify.sh: no unit at $unit"; exit 2; }
[ -x "$bin" ] || { echo "verify.sh: no pitsegd at $bin (pass the built one: build/daemon/pitsegd)"; exit 2; }
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed "s|/usr/bin/pitsegd|$bin|" "$unit" >"$work/pitsegd.service"
echo "== systemd-analyze verify"
# Only the unit's own findings count (the host's other units may warn about themselves).
out=$(systemd-analyze verify "$work/pitsegd.service" 2>&1 || true)
own=$(grep -F "pitsegd.service" <<<"$out" | grep -v -e "Failed to resolve user" -e "Failed to resolve group" || true)
echo "${out:-(no findings)}"
echo "== systemd-analyze security --offline=true"
systemd-analyze security --offline=true "$work/pitsegd.service" 2>&1 | tail -n 25
if [ -n "$own" ]; then echo "verify.sh: the unit has findings"; exit 1; fi
echo "verify.sh: ok"
