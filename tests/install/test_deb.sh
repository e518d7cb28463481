#!/usr/bin/env bash
# The Debian package: cpack writes shapekit_<version>_amd64.deb from this build tree; its Depends come from
# dpkg-shlibdeps plus python3/python3-numpy and must resolve against the archive (apt-get --simulate); it is
# installed with dpkg into a scratch root (safe anywhere: no change to the system), where the CLI's --version,
# `shapekit info` on a CAD file and `import shapekit` run from outside the source tree; then it is removed.
# With SHAPEKIT_TEST_SYSTEM_INSTALL=1 and root (CI's fresh machine, .ci/run) the same checks run on a real
# `apt-get install ./shapekit_*.deb`, then `apt-get purge`. Exit 77 (skipped) without dpkg-dev.
# Usage: test_deb.sh <build dir> <shared dir>
set -euo pipefail
build=$(cd "$1" && pwd) shared=$(cd "$2" 2>/dev/null && pwd || echo "$2")
for tool in cpack dpkg-deb dpkg-shlibdeps dpkg; do
  command -v "$tool" >/dev/null || { echo "skip: $tool not found (scripts/install-deps.sh installs dpkg-dev)"; exit 77; }
done
tmp=$(mktemp -d "${TMPDIR:-/tmp}/shapekit-deb-XXXXXX")
cleanup() {
  if [[ -n ${system_installed:-} ]]; then apt-get purge -y -qq shapekit >/dev/null || true; fi
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

version=$("$build/bin/shapekit" --version | awk '{print $2}')
arch=$(dpkg --print-architecture)
cpack --config "$build/CPackConfig.cmake" -B "$tmp/pkg" >"$tmp/cpack.log" 2>&1 || { cat "$tmp/cpack.log"; fail "cpack"; }
deb=$tmp/pkg/shapekit_${version}_${arch}.deb
[[ -f $deb ]] || { ls "$tmp/pkg"; fail "no $deb"; }
echo "built $(basename "$deb") ($(du -h "$deb" | cut -f1))"

depends=$(dpkg-deb --field "$deb" Depends)
echo "Depends: $depends"
names=$(tr ',' '\n' <<<"$depends" | sed 's/^ *//; s/ .*//')
for dep in libc6 libstdc++6 libgomp1 libassimp5 libssl3 python3 python3-numpy libjs-three; do
  grep -qxF "$dep" <<<"$names" || fail "Depends lacks $dep"
done
grep -q "shape" <<<"$names" && fail "Depends names the package itself"
dpkg-deb --contents "$deb" >"$tmp/contents"
for f in ./usr/bin/shapekit "libshape.so.$version" ./usr/include/libshape/runtime/shape_basis.h \
         cmake/shapekit/shapekitConfig.cmake "/shapekit/__init__.py" "/shapekit/torch.py" \
         ./usr/share/doc/shapekit/runtime.md; do
  grep -qF "$f" "$tmp/contents" || fail "the package lacks $f"
done
if command -v apt-get >/dev/null; then
  # Every dependency resolves to a package of the archive (or an installed one); nothing is changed.
  apt-get install --simulate -qq "$deb" >"$tmp/simulate.log" 2>&1 || { cat "$tmp/simulate.log"; fail "apt-get --simulate"; }
fi

cad=$shared/data/apollocar3d/car_models_json/019-SUV.json
if [[ ! -f $cad ]]; then  # no shared data: a generated mesh stands in for the CAD model
  cad=$tmp/template.obj
  "$build/bin/shapekit" template --out "$cad" >/dev/null
fi

# Runs the installed CLI and module (below root $1, "" for the system) from outside the source tree.
check_installed() {
  local root=$1 env=(env -u PYTHONPATH -u LD_LIBRARY_PATH)
  local pyroot
  pyroot=$(cd "$root/" && find usr/lib -path '*-packages/shapekit' -printf '%h\n' | head -1)
  [[ -n $pyroot ]] || fail "no Python package below $root/usr/lib"
  [[ -z $root ]] || env+=(PYTHONPATH="$root/$pyroot")
  (
    cd "$tmp"
    [[ $("${env[@]}" "$root/usr/bin/shapekit" --version) == "shapekit $version" ]] || fail "$root/usr/bin/shapekit --version"
    "${env[@]}" "$root/usr/bin/shapekit" info "$cad" || fail "shapekit info $cad"
    "${env[@]}" /usr/bin/python3 -c "
import shapekit
assert shapekit.__file__.startswith('$root/usr/'), shapekit.__file__
assert shapekit.__version__ == '$version', shapekit.__version__
print('import shapekit:', shapekit.__version__, shapekit.__file__)"
  )
}

# A scratch root with its own, empty dpkg database: dependencies are not installed there (hence
# --force-depends; they were resolved above) but live in the running system, which the binaries use.
root=$tmp/root
mkdir -p "$root/var/lib/dpkg/info" "$root/var/lib/dpkg/updates"
touch "$root/var/lib/dpkg/status" "$root/var/lib/dpkg/available"
dpkg --root="$root" --force-depends --force-not-root --force-script-chrootless -i "$deb" >"$tmp/dpkg.log" 2>&1 ||
  { cat "$tmp/dpkg.log"; fail "dpkg -i into $root"; }
[[ $(dpkg --root="$root" -s shapekit | sed -n 's/^Version: //p') == "$version" ]] || fail "dpkg -s in the scratch root"
check_installed "$root"
dpkg --root="$root" --force-depends --force-not-root --force-script-chrootless -r shapekit >"$tmp/dpkg.log" 2>&1 ||
  { cat "$tmp/dpkg.log"; fail "dpkg -r"; }
[[ ! -e $root/usr/bin/shapekit ]] || fail "dpkg -r left usr/bin/shapekit"
echo "scratch root: installed, checked, removed"

if [[ ${SHAPEKIT_TEST_SYSTEM_INSTALL:-0} == 1 && $(id -u) -ne 0 ]]; then
  echo "system install not tested: SHAPEKIT_TEST_SYSTEM_INSTALL=1 needs root"
elif [[ ${SHAPEKIT_TEST_SYSTEM_INSTALL:-0} == 1 ]]; then
  if dpkg-query -W -f='${Status}' shapekit 2>/dev/null | grep -q "ok installed"; then fail "shapekit is already installed on this system; not touching it"; fi
  system_installed=1
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$deb" >"$tmp/apt.log" 2>&1 || { cat "$tmp/apt.log"; fail "apt-get install"; }
  check_installed ""
  apt-get purge -y -qq shapekit >"$tmp/apt.log" 2>&1 || { cat "$tmp/apt.log"; fail "apt-get purge"; }
  system_installed=
  [[ ! -e /usr/bin/shapekit ]] || fail "apt-get purge left /usr/bin/shapekit"
  echo "system: apt-get install, checked, apt-get purge"
fi
