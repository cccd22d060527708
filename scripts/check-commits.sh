#!/bin/sh
# The commit messages since a base (docs/contributing.md §7): a subject of at most 72 characters,
# and when there is a body, a blank line between the two. Run by .ci/run on the change it tidies.
#
#   scripts/check-commits.sh BASE   the commits of HEAD not in BASE (e.g. origin/main, HEAD~3)
set -eu
cd "$(dirname "$0")/.."
if [ $# -ne 1 ]; then
  echo "usage: scripts/check-commits.sh BASE" >&2
  exit 2
fi
if ! base=$(git merge-base "$1" HEAD 2>/dev/null); then
  echo "check-commits: $1: no merge base with HEAD (not a revision, or a shallow clone)" >&2
  exit 2
fi
bad=0
for c in $(git rev-list --no-merges "$base..HEAD"); do
  subject=$(git log -1 --format=%s "$c")
  # Characters, not bytes: a subject may hold "≤" or "σ".
  length=$(printf '%s' "$subject" | python3 -c 'import sys; print(len(sys.stdin.read()))')
  if [ "$length" -gt 72 ]; then
    echo "check-commits: $(git rev-parse --short "$c"): subject of $length characters (at most 72; the detail goes in the body): $subject" >&2
    bad=1
  fi
  second=$(git log -1 --format=%B "$c" | sed -n 2p)
  if [ -n "$second" ]; then
    echo "check-commits: $(git rev-parse --short "$c"): no blank line between the subject and the body" >&2
    bad=1
  fi
done
if [ "$bad" -ne 0 ]; then exit 1; fi
echo "check-commits: $(git rev-list --no-merges --count "$base..HEAD") commit(s) since $(git rev-parse --short "$base"): fine"
