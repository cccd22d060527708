#!/bin/sh
# The main job, until the bench exists: the four algorithms compared by covariance analysis
# (reported vs true heading σ) and the closed-form azimuth error budget, static vs rotating.
set -eu
cd "$(dirname "$0")/.."
scripts/build.sh >/dev/null
echo "== nfbench covariance (heading 1-sigma, deg: what each filter reports vs its true error) =="
build/app/nfbench covariance "$@"
echo
echo "== nfbench budget (closed-form azimuth error per gyro noise source, deg, 600 s) =="
build/app/nfbench budget
