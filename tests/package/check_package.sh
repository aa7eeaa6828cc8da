#!/usr/bin/env bash
# ctest package_install_and_deb (label package): installs the build into a scratch prefix, builds
# tests/package/consumer against it with find_package(stereomap), runs it, then makes the two
# .deb packages with CPack and checks their dependencies and contents (docs/packaging.md).
#   check_package.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$(realpath "$1") src=$(realpath "$2")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "package: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$work/prefix" >"$work/install.log" || fail "cmake --install failed"
[[ -x $work/prefix/bin/stereomap ]] || fail "the install has no bin/stereomap"
config=$(find "$work/prefix" -name stereomapConfig.cmake)
[[ -n $config ]] || fail "the install has no stereomapConfig.cmake"
if find "$work/prefix/include" -name '*_test*' -o -name 'test_*' | grep -q .; then
  fail "test headers were installed: $(find "$work/prefix/include" -name '*test*' | head -3)"
fi

cmake -S "$src/tests/package/consumer" -B "$work/consumer" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$work/prefix" >"$work/configure.log" 2>&1 ||
  { cat "$work/configure.log" >&2; fail "the consumer project does not configure"; }
cmake --build "$work/consumer" >"$work/build.log" 2>&1 ||
  { tail -30 "$work/build.log" >&2; fail "the consumer project does not build"; }
out=$("$work/consumer/consumer") || fail "the consumer failed: $out"
[[ $out == "consumer: d = 7" ]] || fail "the consumer printed '$out', not 'consumer: d = 7'"

(cd "$work" && cpack --config "$build/CPackConfig.cmake" -B "$work/deb" >"$work/cpack.log" 2>&1) ||
  { tail -30 "$work/cpack.log" >&2; fail "cpack failed"; }
runtime=$(find "$work/deb" -maxdepth 1 -name 'stereomap_*.deb')
dev=$(find "$work/deb" -maxdepth 1 -name 'stereomap-dev_*.deb')
[[ -n $runtime && -n $dev ]] || fail "cpack made $(ls "$work/deb"), not stereomap and stereomap-dev"
depends=$(dpkg-deb -f "$runtime" Depends)
for p in libopencv-core406 libopencv-calib3d406 libyaml-cpp0.7 libc6; do
  [[ $depends == *"$p"* ]] || fail "stereomap's Depends lacks $p: $depends"
done
[[ $depends != *-dev* ]] || fail "stereomap's Depends names a -dev package: $depends"
[[ $(dpkg-deb -f "$dev" Depends) == *libopencv-core-dev* ]] || fail "stereomap-dev's Depends lacks libopencv-core-dev"
dpkg-deb -x "$runtime" "$work/root"
version=$("$work/root/usr/bin/stereomap" --version)
[[ $version == "stereomap 0.1.0" ]] || fail "the packaged stereomap says '$version'"
# Listed first, then searched: grep -q would stop reading and break dpkg-deb's pipe.
contents=$(dpkg-deb -c "$dev")
[[ $contents == *cmake/stereomap/stereomapConfig.cmake* ]] ||
  fail "stereomap-dev has no stereomapConfig.cmake"
runtime_contents=$(dpkg-deb -c "$runtime")
for f in usr/bin/stereomap usr/share/man/man1/stereomap.1 \
    usr/share/bash-completion/completions/stereomap usr/share/zsh/vendor-completions/_stereomap; do
  [[ $runtime_contents == *"./$f"* ]] || fail "the stereomap package has no /$f"
done
echo "package: install, find_package(stereomap) and both .deb packages checked"
echo "package: stereomap Depends: $depends"
