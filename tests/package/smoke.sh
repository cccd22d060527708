#!/bin/sh
# The Debian package on this machine, as a lab would use it (docs/install.md "Checked in CI"):
# lintian (no error; every warning overridden with its reason in packaging/lintian-overrides),
# `apt-get install` of the .deb, then from an empty directory outside any checkout: the demo
# campaign from the installed examples, its HTML report, `man -w nfbench-run`, the desktop app
# offscreen as the menu starts it; then `apt-get remove` and nothing of the package left.
# As root (CI), or with sudo. Usage: tests/package/smoke.sh [nfbench_VERSION_ARCH.deb]
set -eu
deb=${1:-$(ls nfbench_*.deb 2>/dev/null | head -1)}
[ -f "$deb" ] || { echo "smoke: no package ($deb); build it with scripts/package.sh" >&2; exit 1; }
deb=$(cd "$(dirname "$deb")" && pwd)/$(basename "$deb")
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
failures=0
fail() { echo "smoke: FAIL: $*" >&2; failures=$((failures + 1)); }
say() { echo "smoke: $*"; }

say "$(basename "$deb"), $(du -k "$deb" | cut -f1) KiB, installs $(dpkg-deb -f "$deb" Installed-Size) KiB"
say "Depends: $(dpkg-deb -f "$deb" Depends)"
for test_only in libgtest libgmock libbenchmark postgresql mbpoll python3 -dev; do
  dpkg-deb -f "$deb" Depends | tr ',' '\n' | grep -q -- "$test_only" && fail "Depends pulls $test_only"
done

# lintian: errors and warnings both fail (overridden ones are not reported as such).
# Its infos (I:) are printed and do not fail; docs/install.md "lintian" says why each is left.
lint_rc=0
lintian_out=$(lintian --fail-on error,warning --display-info "$deb" 2>&1) || lint_rc=$?
lintian_out=$(echo "$lintian_out" | grep -v 'with root privileges' || true)
[ "$lint_rc" -eq 0 ] || fail "lintian exited $lint_rc"
say "lintian: $(echo "$lintian_out" | grep -c '^E:') errors, $(echo "$lintian_out" | grep -c '^W:') warnings"
[ -z "$lintian_out" ] || echo "$lintian_out"

export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get install -y -qq "$deb" >/dev/null || { fail "apt-get install"; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
mkdir home runtime
chmod 700 runtime
export HOME="$work/home" XDG_RUNTIME_DIR="$work/runtime"
unset XDG_DATA_HOME XDG_CONFIG_HOME

[ "$(command -v nfbench)" = /usr/bin/nfbench ] || fail "nfbench is not /usr/bin/nfbench"
v=$(nfbench --version)
[ "$v" = "$(dpkg-query -W -f='${Version}' nfbench)" ] || fail "nfbench --version $v is not the package's version"
nfbench run --help | grep -q /usr/share/doc/nfbench/docs/campaign-plan.md || fail "run --help does not name the installed manual"
nfbench run --campaign demo --db demo.db --quiet || fail "nfbench run --campaign demo"
nfbench report --db demo.db --format html --out report.html || fail "nfbench report --format html"
grep -qF "Recorded by nfbench $v." report.html || fail "the report does not name nfbench $v"
grep -q '<h2>RMS heading error' report.html || fail "report.html has no RMS table"
man -w nfbench-run >/dev/null || fail "man -w nfbench-run"
desktop-file-validate /usr/share/applications/nfbench.desktop || fail "desktop-file-validate"
# The menu's command line (the .desktop entry's Exec), offscreen, on the simulated devices.
exec_line=$(sed -n 's/^Exec=//p' /usr/share/applications/nfbench.desktop)
# shellcheck disable=SC2086
QT_QPA_PLATFORM=offscreen $exec_line --sim --campaign demo --autostart --quit-when-done >gui.log 2>&1 ||
  fail "nfbench-gui from the menu's command line: $(tail -3 gui.log)"
[ -s "$HOME/.local/share/nfbench/nfbench.db" ] || fail "the menu's nfbench-gui did not use ~/.local/share/nfbench/nfbench.db"
[ ! -e nfbench.db ] || fail "the menu's nfbench-gui wrote nfbench.db in the working directory"
bash -c '. /usr/share/bash-completion/completions/nfbench && complete -p nfbench' >/dev/null ||
  fail "bash completion"
cd /

$SUDO apt-get remove -y -qq nfbench >/dev/null || fail "apt-get remove"
for p in /usr/bin/nfbench /usr/bin/nfbench-gui /usr/share/nfbench /usr/share/doc/nfbench \
  /usr/share/applications/nfbench.desktop /usr/share/man/man1/nfbench-run.1.gz; do
  [ ! -e "$p" ] || fail "$p left after apt-get remove"
done
if [ "$failures" -eq 0 ]; then
  say "all checks passed"
else
  say "$failures checks failed"
fi
exit "$failures"
