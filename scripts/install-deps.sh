#!/bin/sh
# Installs the Debian 12 packages nfbench builds and tests with. Skips apt entirely (no update,
# no install) when every package is already present, so a warm run takes about a second.
# --ci adds the tools only CI needs: clang-format-14 and clang-tidy-14 (scripts/check-format.sh,
# scripts/tidy.sh), and lintian, desktop-file-utils and man-db, which check the Debian package
# (tests/package/smoke.sh).
set -eu

# Why each is here (see README "Dependencies"):
# (libpq-dev libpqxx-dev: the lab store's PostgreSQL client; postgresql: the real server its tests start;
# help2man dpkg-dev file: the man pages from --help, and CPack's Debian package with its computed
# dependencies, scripts/package.sh)
PACKAGES="
g++ cmake ninja-build make pkg-config
libeigen3-dev
nlohmann-json3-dev
libcli11-dev
libfmt-dev
libgtest-dev libgmock-dev
libbenchmark-dev
libmodbus-dev
libsqlite3-dev libsqlitecpp-dev zlib1g-dev
libpq-dev libpqxx-dev postgresql
python3
mbpoll socat can-utils python3-can python3-canmatrix cmark-gfm sqlite3
qtbase5-dev libqwt-qt5-dev libqt5svg5-dev fonts-dejavu-core
help2man dpkg-dev file
"
if [ "${1:-}" = "--ci" ]; then
  PACKAGES="$PACKAGES clang-format-14 clang-tidy-14 lintian desktop-file-utils man-db"
fi

missing=""
for p in $PACKAGES; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing="$missing $p"
  fi
done

if [ -z "$missing" ]; then
  echo "install-deps: all packages present"
else
  echo "install-deps: installing:$missing"
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  # shellcheck disable=SC2086
  $SUDO apt-get install -y -qq --no-install-recommends $missing
fi

# The third-party Modbus server the turntable driver is tested against (tests/peers/): npm's
# modbus-serial, pinned by its package-lock.json. Skipped when already installed; a failure
# (no registry) leaves the peer test to report itself skipped.
peers="$(dirname "$0")/../tests/peers/modbus-serial"
if [ -f "$peers/package-lock.json" ] && [ ! -d "$peers/node_modules/modbus-serial" ] && command -v npm >/dev/null; then
  echo "install-deps: npm ci in tests/peers/modbus-serial"
  (cd "$peers" && npm ci --omit=optional --no-audit --no-fund --loglevel=error) ||
    echo "install-deps: warning: npm ci failed; the modbus-serial peer test will be skipped"
fi
