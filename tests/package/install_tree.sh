#!/bin/sh
# The install tree (docs/install.md): `cmake --install` of the build into a scratch DESTDIR holds
# the programs, the examples with their DBCs, the register profiles, the manual, a man page for
# the program and for every subcommand its --help lists, a valid .desktop entry and icon, and bash
# completion that parses and registers itself. Then, from an empty directory, examples are found
# by name (the given path first) and the desktop app started as the menu starts it keeps its
# database in the XDG data directory. Needs: NF_BUILD_DIR, NF_EXAMPLES_DIR (the compiled-in one).
. "$(dirname "$0")/../app/lib.sh"
: "${NF_BUILD_DIR:?}" "${NF_EXAMPLES_DIR:?}"
root="$tmp/root"
if ! DESTDIR="$root" cmake --install "$NF_BUILD_DIR" --prefix /usr >"$tmp/install.log" 2>&1; then
  cat "$tmp/install.log" >&2
  fail "cmake --install failed"
  finish package_install_tree
fi
share="$root/usr/share"
for f in usr/bin/nfbench usr/bin/nfbench-gui \
  usr/share/nfbench/examples/demo-campaign.json usr/share/nfbench/examples/paper-campaign.json \
  usr/share/nfbench/examples/reference-params.json usr/share/nfbench/examples/imu-profiles/float-imu.dbc \
  usr/share/nfbench/examples/imu-profiles/j1939-imu.json usr/share/nfbench/docs/nfbench-imu.dbc \
  usr/share/nfbench/register-profiles/default.json usr/share/doc/nfbench/README.md \
  usr/share/doc/nfbench/docs/campaign-plan.md usr/share/doc/nfbench/docs/install.md \
  usr/share/doc/nfbench/copyright usr/share/doc/nfbench/changelog.gz \
  usr/share/applications/nfbench.desktop usr/share/icons/hicolor/scalable/apps/nfbench.svg \
  usr/share/bash-completion/completions/nfbench usr/share/bash-completion/completions/nfbench-gui \
  usr/share/lintian/overrides/nfbench usr/share/man/man1/nfbench.1.gz usr/share/man/man1/nfbench-gui.1.gz; do
  [ -s "$root/$f" ] || fail "install tree: $f missing or empty"
done
# Every relative DBC reference of a shipped IMU profile resolves inside the install tree.
for p in "$share"/nfbench/examples/imu-profiles/*.json; do
  dbc=$(sed -n 's/^ *"dbc": *"\([^"]*\)".*/\1/p' "$p")
  [ -z "$dbc" ] || [ -f "$(dirname "$p")/$dbc" ] || fail "$(basename "$p"): dbc $dbc not in the install tree"
done

# A man page per subcommand that --help lists, at every level (nfbench-db-backup), each with
# the command's own options in it.
nfbench="$root/usr/bin/nfbench"
subcommands() { "$nfbench" "$@" --help | sed -n '/^Subcommands:/,/^$/s/^  \([a-z][a-z0-9-]*\)  .*/\1/p'; }
count=0
check_page() {
  page=$1
  shift
  man="$share/man/man1/nfbench-$page.1.gz"
  count=$((count + 1))
  if [ ! -s "$man" ]; then
    fail "no man page nfbench-$page"
    return
  fi
  zcat "$man" | grep -q "^\\.TH \"\\?NFBENCH-$(echo "$page" | tr a-z A-Z)" || fail "nfbench-$page.1: title is not its own"
  # The command's first option after --help is in the page: it is this command's help, not another's.
  opt=$("$nfbench" "$@" --help 2>/dev/null | sed -n 's/^  \(--[a-z][a-z0-9-]*\).*/\1/p' | grep -v '^--help$' | head -1)
  [ -z "$opt" ] || zcat "$man" | sed 's/\\-/-/g' | grep -q -- "$opt" || fail "nfbench-$page.1 lacks its option $opt"
}
for cmd in $(subcommands); do
  check_page "$cmd" "$cmd"
  for sub in $(subcommands "$cmd"); do check_page "$cmd-$sub" "$cmd" "$sub"; done
done
[ "$count" -ge 14 ] || fail "only $count subcommands found in nfbench --help"
zcat "$share/man/man1/nfbench-run.1.gz" | sed 's/\\-/-/g' | grep -q -- '--campaign' || fail "nfbench-run.1 lacks --campaign"

if command -v desktop-file-validate >/dev/null; then
  desktop-file-validate "$share/applications/nfbench.desktop" || fail "desktop-file-validate nfbench.desktop"
else
  echo "package_install_tree: desktop-file-validate not installed: .desktop not validated"
fi
grep -q '^Exec=nfbench-gui ' "$share/applications/nfbench.desktop" || fail "nfbench.desktop does not start nfbench-gui"
for c in nfbench nfbench-gui; do
  f="$share/bash-completion/completions/$c"
  bash -n "$f" || fail "completion $c: bash -n"
  bash -c ". '$f' && complete -p $c" >/dev/null 2>&1 || fail "completion $c does not register"
done
# The completion knows run's options and db's nested subcommand: it is the CLI's own definition.
words=$(bash -c ". '$share/bash-completion/completions/nfbench'
  COMP_WORDS=(nfbench run --ca); COMP_CWORD=2; _nfbench; echo \"\${COMPREPLY[*]}\"
  COMP_WORDS=(nfbench db ''); COMP_CWORD=2; _nfbench; echo \"\${COMPREPLY[*]}\"
  COMP_WORDS=(nfbench run --campaign demo --d); COMP_CWORD=4; _nfbench; echo \"\${COMPREPLY[*]}\"")
[ "$words" = "--campaign --campaign-id
backup migrate
--db" ] || fail "completion offers: $(echo "$words" | tr '\n' '|')"

# Examples by name from an empty directory: the given path first, then the examples directory.
if [ ! -d "$NF_EXAMPLES_DIR" ]; then
  echo "package_install_tree: $NF_EXAMPLES_DIR does not exist (a package build, not installed): skipped the rest"
  [ "$failures" -eq 0 ] && exit 77
  finish package_install_tree
fi
mkdir "$tmp/empty" && cd "$tmp/empty" || exit 1
"$nfbench" run --campaign demo --db demo.db --quiet >run.out 2>&1 || fail "run --campaign demo: $(cat run.out)"
"$nfbench" report --db demo.db --format md | grep -q '^# Campaign report: demo' || fail "the demo plan did not run"
sed 's/"name": *"[^"]*"/"name": "local-demo"/' "$NF_EXAMPLES_DIR/demo-campaign.json" >demo
"$nfbench" run --campaign demo --db local.db --quiet >run.out 2>&1 || fail "run --campaign ./demo: $(cat run.out)"
"$nfbench" report --db local.db --format md | grep -q '^# Campaign report: local-demo' ||
  fail "a file named demo here did not come before the example"
rm -f demo
if "$nfbench" run --campaign nosuch --db x.db >err.out 2>&1; then fail "run --campaign nosuch exited 0"; fi
grep -q "^nfbench run: error: --campaign nosuch: .*nosuch-campaign.json.* in $NF_EXAMPLES_DIR\$" err.out ||
  fail "unknown example: $(cat err.out)"
[ ! -e x.db ] || fail "an unknown example created the database"

# The menu's command line (Exec= of the .desktop entry): the database in $XDG_DATA_HOME/nfbench.
export QT_QPA_PLATFORM=offscreen HOME="$tmp/home" XDG_DATA_HOME="$tmp/xdg" XDG_CONFIG_HOME="$tmp/config"
export XDG_RUNTIME_DIR="$tmp/runtime"
mkdir -p "$HOME" "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
"$root/usr/bin/nfbench-gui" --user-data --sim --campaign demo --autostart --quit-when-done >gui.out 2>&1 ||
  fail "nfbench-gui --user-data: $(tail -3 gui.out)"
[ -s "$XDG_DATA_HOME/nfbench/nfbench.db" ] || fail "no database in \$XDG_DATA_HOME/nfbench"
[ ! -e nfbench.db ] || fail "--user-data wrote nfbench.db in the working directory"
# Without it (the README's command line), the working directory's nfbench.db, as before.
rm -rf "$XDG_CONFIG_HOME"
"$root/usr/bin/nfbench-gui" --sim --campaign demo --autostart --quit-when-done >gui.out 2>&1 ||
  fail "nfbench-gui: $(tail -3 gui.out)"
[ -s nfbench.db ] || fail "nfbench-gui without --user-data did not use ./nfbench.db"
finish package_install_tree
