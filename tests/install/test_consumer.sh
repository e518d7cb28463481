#!/usr/bin/env bash
# `cmake --install` of this build tree into a staging prefix; checks the installed layout; then configures
# tests/consumer against the installed tree alone (find_package(shapekit REQUIRED)), builds it and runs it on
# GSNet's release. Exit 77 (skipped) at the end where the release is absent; everything else still runs.
# Usage: test_consumer.sh <build dir> <shared dir>
set -euo pipefail
build=$(cd "$1" && pwd) shared=$(cd "$2" 2>/dev/null && pwd || echo "$2")
src=$(cd "$(dirname "$0")/../.." && pwd)
tmp=$(mktemp -d "${TMPDIR:-/tmp}/shapekit-install-XXXXXX")
trap 'rm -rf "$tmp"' EXIT
prefix=$tmp/prefix

fail() { echo "FAIL: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$prefix" >"$tmp/install.log"
version=$("$build/bin/shapekit" --version | awk '{print $2}')
echo "installed shapekit $version into $prefix"

libdir=$(cd "$prefix" && find lib -name libshape.so -printf '%h\n' | head -1)
[[ -n $libdir ]] || fail "no libshape.so link below $prefix/lib"
real=$prefix/$libdir/libshape.so.$version
[[ -f $real ]] || fail "no $real"
soname=$(readelf -d "$real" | sed -n 's/.*SONAME.*\[\(.*\)\]/\1/p')
[[ $soname == "libshape.so.${version%.*}" ]] || fail "SONAME is '$soname', expected libshape.so.${version%.*}"
[[ -L $prefix/$libdir/$soname ]] || fail "no $soname link"
# Only namespace shape is exported (no CGAL/OpenMesh/FLANN template code).
foreign=$(nm -D --defined-only -C "$real" | awk '{$1=""; $2=""; print}' | grep -v 'shape::' | grep -vc '^ *$' || true)
[[ $foreign -eq 0 ]] || fail "libshape.so exports $foreign symbols outside namespace shape"
for f in include/libshape/runtime/shape_basis.h include/libshape/core/version.h include/libshape/core/error.h \
         "$libdir/cmake/shapekit/shapekitConfig.cmake" "$libdir/cmake/shapekit/shapekitConfigVersion.cmake" \
         "$libdir/cmake/shapekit/shapekitTargets.cmake" share/doc/shapekit/runtime.md share/doc/shapekit/CHANGELOG.md \
         bin/shapekit; do
  [[ -e $prefix/$f ]] || fail "not installed: $f"
done
if grep -rqF -e "$src" -e "$build" "$prefix/$libdir/cmake/shapekit"; then
  fail "the installed CMake package refers to the source or build tree"
fi
# The public headers include nothing but Eigen, nlohmann_json, the standard library and each other.
if grep -rhE '^#include <' "$prefix/include/libshape" | grep -vE '<(Eigen/|nlohmann/)|<[a-z_]+>' ; then
  fail "a public header includes a private dependency (above)"
fi

# The installed CLI and Python module work from the prefix, from outside the source tree.
cd "$tmp"
[[ $("$prefix/bin/shapekit" --version) == "shapekit $version" ]] || fail "installed CLI --version"
pydir=$(cd "$prefix" && find lib -path '*-packages/shapekit' -printf '%h\n' | head -1)
[[ -n $pydir ]] || fail "no Python package below $prefix/lib"
PYTHONPATH=$prefix/$pydir /usr/bin/python3 -c "
import shapekit, sys
assert shapekit.__file__.startswith('$prefix'), shapekit.__file__
assert shapekit.__version__ == '$version', shapekit.__version__
print('installed module', shapekit.__version__, shapekit.__file__)"

# The consumer, against the installed tree only.
cmake -S "$src/tests/consumer" -B "$tmp/consumer" -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$prefix" \
  -Dshapekit_DIR="$prefix/$libdir/cmake/shapekit" >"$tmp/consumer-configure.log" || {
  cat "$tmp/consumer-configure.log"
  fail "configuring the consumer"
}
cmake --build "$tmp/consumer" >"$tmp/consumer-build.log" 2>&1 || {
  cat "$tmp/consumer-build.log"
  fail "building the consumer"
}
grep -q -- "-I$src\|-I$build" "$tmp/consumer/CMakeFiles/blend_bundle.dir/flags.make" &&
  fail "the consumer compiled against the source or build tree"
set +e
"$tmp/consumer/blend_bundle" "$shared/reference/gsnet-release"
status=$?
set -e
[[ $status -eq 0 || $status -eq 77 ]] || fail "the consumer failed (status $status)"
# ldd's whole output first: `ldd | grep -q` fails under pipefail when grep stops reading early (SIGPIPE).
libs=$(ldd "$tmp/consumer/blend_bundle")
grep -q "$prefix/$libdir/libshape.so" <<<"$libs" || fail "the consumer did not load the installed libshape.so"
exit $status
