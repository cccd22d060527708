#!/bin/sh
# One version everywhere (docs/install.md "One version"): `nfbench --version` and
# `nfbench-gui --version` print CMake's project version, plus the checkout's git description when
# built from one, and a campaign's report names the same version as the build that ran it.
# Needs: NFBENCH, NFBENCH_GUI (optional), NF_PROJECT_VERSION, NF_SOURCE_DIR.
. "$(dirname "$0")/../app/lib.sh"
: "${NF_PROJECT_VERSION:?}" "${NF_SOURCE_DIR:?}"
v=$("$NFBENCH" --version)
case $v in
  "$NF_PROJECT_VERSION" | "$NF_PROJECT_VERSION+git."*) ;;
  *) fail "nfbench --version = '$v', not CMake's project version $NF_PROJECT_VERSION" ;;
esac
# The commit, from git itself: the version of a checkout's build names the commit it was built at.
if commit=$(git -C "$NF_SOURCE_DIR" rev-parse --short HEAD 2>/dev/null); then
  case $v in *"$commit"*) ;; *) fail "nfbench --version = '$v' does not name the checkout's commit $commit" ;; esac
fi
# A Debian version: digits first, then only [A-Za-z0-9.+~] (no '-' without a Debian revision).
echo "$v" | grep -Eq '^[0-9][A-Za-z0-9.+~]*$' || fail "'$v' is not a Debian upstream version"
if [ -n "${NFBENCH_GUI:-}" ]; then
  g=$(QT_QPA_PLATFORM=offscreen "$NFBENCH_GUI" --version 2>/dev/null)
  [ "$g" = "$v" ] || fail "nfbench-gui --version = '$g', nfbench --version = '$v'"
fi
cd "$tmp" || exit 1
"$NFBENCH" run --campaign "$NF_SOURCE_DIR/examples/demo-campaign.json" --db demo.db --quiet >run.out 2>&1 ||
  fail "demo run: $(cat run.out)"
"$NFBENCH" report --db demo.db --format md | grep -qxF "Recorded by nfbench $v." ||
  fail "the report does not say 'Recorded by nfbench $v.'"
"$NFBENCH" report --db demo.db --format html | grep -qF "<p class=\"provenance\">Recorded by nfbench $v.</p>" ||
  fail "the HTML report does not name version $v"
finish package_version
