#!/bin/sh
# Builds the Debian package, ./nfbench_<version>_<arch>.deb (docs/install.md). Then:
#   sudo apt install ./nfbench_*.deb
# The build directory is build-pkg (NF_BUILD_DIR names another, e.g. CI's build, which then needs
# to rebuild only the two programs). It is configured with the installed paths compiled in
# (NF_INSTALLED_PATHS=ON, prefix /usr), so help texts, man pages and About name
# /usr/share/doc/nfbench; only the programs, man pages and completion are built, not the tests.
# Extra arguments go to CMake's configure.
set -eu
cd "$(dirname "$0")/.."
build_dir=${NF_BUILD_DIR:-build-pkg}
env NF_BUILD_DIR="$build_dir" NF_BUILD_TARGETS=nf_package_files \
  scripts/build.sh -DNF_INSTALLED_PATHS=ON -DCMAKE_INSTALL_PREFIX=/usr "$@"
if [ ! -f "$build_dir/man/man1/nfbench-run.1.gz" ]; then
  echo "package: $build_dir/man/man1 has no man pages: install help2man (scripts/install-deps.sh) and rerun" >&2
  exit 1
fi
out="$build_dir/cpack"
rm -rf "$out"
cpack --config "$build_dir/CPackConfig.cmake" -B "$out" >"$build_dir/cpack.log" 2>&1 || {
  cat "$build_dir/cpack.log" >&2
  exit 1
}
rm -f nfbench_*.deb
for deb in "$out"/nfbench_*.deb; do
  cp "$deb" .
  echo "package: $(basename "$deb") ($(du -k "$deb" | cut -f1) KiB)"
done
