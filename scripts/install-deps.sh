#!/bin/sh
# Installs the Debian 12 packages nfbench builds and tests with. Skips apt entirely (no update,
# no install) when every package is already present, so a warm run takes about a second.
set -eu

# Why each is here (see README "Dependencies"):
PACKAGES="
g++ cmake ninja-build make pkg-config
libeigen3-dev
nlohmann-json3-dev
libcli11-dev
libgtest-dev libgmock-dev
libbenchmark-dev
python3
"

missing=""
for p in $PACKAGES; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing="$missing $p"
  fi
done

if [ -z "$missing" ]; then
  echo "install-deps: all packages present"
  exit 0
fi

echo "install-deps: installing:$missing"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
# shellcheck disable=SC2086
$SUDO apt-get install -y -qq --no-install-recommends $missing
