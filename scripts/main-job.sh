#!/bin/sh
# The main job: the simulated paper campaign (6 azimuths x 5 repeats x 4 algorithms, 600 s of fine
# alignment each), headless, through the simulated turntable (Modbus TCP) and IMU (CAN frames),
# into the default SQLite file nfbench.db; prints the RMS table at the end. Extra arguments go to
# `nfbench run` (e.g. --resume after an interruption).
set -eu
cd "$(dirname "$0")/.."
scripts/build.sh >/dev/null
exec build/app/nfbench run --campaign examples/paper-campaign.json --sim --db nfbench.db "$@"
