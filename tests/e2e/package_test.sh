#!/usr/bin/env bash
# Builds the Debian package from a configured build folder and checks it: file name, control
# fields, contents, and (extracted into a scratch root with dpkg -x, never the real root) the
# installed files, that the tool runs, and that systemd-analyze accepts any installed unit.
#   tests/e2e/package_test.sh <build folder> <version> <with-daemon|no-daemon>
# Exit 77 (CTest: skipped) when dpkg-deb or cpack is missing.
set -euo pipefail
build=$(cd "$1" && pwd)
version=$2
daemon=$3
source=$(cd "$(dirname "$0")/../.." && pwd)

for tool in dpkg-deb dpkg cpack; do
  if ! command -v "$tool" > /dev/null; then
    echo "SKIP: $tool not found; the Debian package cannot be built or inspected here"
    exit 77
  fi
done

fail() { echo "FAIL: $*" >&2; exit 1; }
work=$(mktemp -d "$build/package_test.XXXXXX")
trap 'rm -rf "$work"' EXIT

arch=$(dpkg --print-architecture)
(cd "$work" && cpack -G DEB --config "$build/CPackConfig.cmake" -B "$work/out" > cpack.log 2>&1) ||
  { cat "$work/cpack.log" >&2; fail "cpack -G DEB failed"; }
deb="$work/out/pitseg_${version}_${arch}.deb"
[ -f "$deb" ] || { ls -l "$work/out" >&2; fail "no $(basename "$deb")"; }
echo "built $(basename "$deb") ($(stat -c %s "$deb") bytes)"

info=$(dpkg-deb -I "$deb")
echo "$info"
field() { dpkg-deb -f "$deb" "$1"; }
[ "$(field Package)" = pitseg ] || fail "Package is '$(field Package)'"
[ "$(field Version)" = "$version" ] || fail "Version is '$(field Version)'"
[ "$(field Architecture)" = "$arch" ] || fail "Architecture is '$(field Architecture)'"
[ -n "$(field Maintainer)" ] || fail "no Maintainer"
depends=$(field Depends)
for lib in libc6 libstdc++6 libyaml-cpp; do
  grep -q "$lib" <<< "$depends" || fail "Depends lacks $lib (dpkg-shlibdeps): $depends"
done
grep -q "pitseg" <<< "$depends" && fail "Depends names the package itself: $depends"

contents=$(dpkg-deb -c "$deb")
echo "$contents"
has() { grep -qE " \./$1\$" <<< "$contents" || fail "package lacks /$1"; }
has usr/bin/pitseg
has etc/pitseg/rig.yaml
has usr/share/doc/pitseg/README.md
has usr/share/doc/pitseg/docs/formats.md
if [ "$daemon" = with-daemon ]; then has usr/bin/pitsegd; fi
if [ -f "$source/config/pitsegd.yaml" ]; then has etc/pitseg/pitsegd.yaml; fi
for u in "$source"/systemd/*.service; do
  [ -e "$u" ] && has "lib/systemd/system/$(basename "$u")"
done
grep -qE '\./usr/(lib|include)/' <<< "$contents" && fail "package ships libraries or headers"
# Whole outputs first, then grep: with pipefail, `producer | grep -q` fails at random when grep
# exits at its first match and the producer, still writing, dies of SIGPIPE.
control=$(dpkg-deb --ctrl-tarfile "$deb" | tar -tf -)
grep -q '^\./conffiles$' <<< "$control" || fail "no conffiles"
conffiles=$(dpkg-deb --ctrl-tarfile "$deb" | tar -xOf - ./conffiles)
grep -qx /etc/pitseg/rig.yaml <<< "$conffiles" ||
  fail "/etc/pitseg/rig.yaml is not a conffile"

root="$work/root"
dpkg -x "$deb" "$root"
[ -x "$root/usr/bin/pitseg" ] || fail "pitseg not executable after dpkg -x"
file_out=$(file -b "$root/usr/bin/pitseg" 2> /dev/null || true)
case $file_out in *"not stripped"*) fail "pitseg is not stripped: $file_out" ;; esac
"$root/usr/bin/pitseg" --help > "$work/help.txt" || fail "installed pitseg --help failed"
grep -q nav "$work/help.txt" || fail "pitseg --help does not list its commands"
cmp -s "$root/etc/pitseg/rig.yaml" "$source/config/rig.yaml" ||
  fail "installed rig.yaml differs from config/rig.yaml"

units=$(find "$root/lib/systemd/system" -maxdepth 1 -type f 2> /dev/null || true)
if [ -z "$units" ]; then
  echo "no systemd unit in the package yet (systemd/ has none): unit check skipped"
elif ! command -v systemd-analyze > /dev/null; then
  echo "systemd-analyze not found: unit check skipped"
else
  # The unit as installed, its ExecStart pointed at the installed binary (verify needs it to exist).
  for u in $units; do
    "$source/systemd/verify.sh" "$root/usr/bin/pitsegd" "$u" > "$work/verify.log" 2>&1 ||
      { cat "$work/verify.log" >&2; fail "systemd-analyze verify rejects $(basename "$u")"; }
    echo "systemd-analyze verify accepts $(basename "$u") as installed"
  done
fi
echo "package ok"
