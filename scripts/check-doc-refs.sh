#!/usr/bin/env bash
# Every document the repository cites must be in the repository: someone who clones it has nothing
# else. Fails (exit 1, one `file:line: reason` per finding) on
#   * a reference to the design notes the project started from, or to a folder beside the checkout;
#   * `docs/NAME.md` (anywhere) or `NAME.md` (inside docs/) naming a file that does not exist;
#   * `… NAME.md §N[.M]` naming a section that file has no numbered heading for;
#   * a file or folder in docs/ that the index docs/README.md does not link, as `](NAME)`.
# Runs as the CTest test `doc_refs` (label unit). Usage: scripts/check-doc-refs.sh [REPO_ROOT]
set -u
export LC_ALL=C
root=${1:-"$(cd "$(dirname "$0")/.." && pwd)"}
cd "$root" || { echo "check-doc-refs: cannot enter $root" >&2; exit 2; }
self=scripts/check-doc-refs.sh

# The file list: tracked files in a git checkout (untracked new files too), everything otherwise.
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  mapfile -t files < <(git ls-files --cached --others --exclude-standard | sort -u)
else
  mapfile -t files < <(find . -type f -not -path './build*' -not -path './.git/*' | sed 's|^\./||' | sort)
fi
text_files=()
for f in "${files[@]}"; do
  [[ -f $f && $f != "$self" && $f != build/* && $f != */node_modules/* ]] || continue
  grep -Iq . "$f" 2>/dev/null || continue  # binary or empty
  text_files+=("$f")
done

status=0
fail() { echo "$1: $2"; status=1; }

# 1. Documents that are not in the repository. The names are split so this file does not match.
forbidden='ESTIMATION''\.md|ARCHITECTURE''\.md|TOOLCHAIN''\.md|STYLE''\.md|\.\./shared|shared/(design|seed)|000_e7aa''3fbf2ab631dd'
while IFS= read -r hit; do
  fail "${hit%%:*}:$(cut -d: -f2 <<<"$hit")" "cites a document outside the repository: $(cut -d: -f3- <<<"$hit" | sed 's/^[[:space:]]*//' | cut -c1-100)"
done < <(grep -nHE "$forbidden" "${text_files[@]}" 2>/dev/null)

# Does FILE have a heading numbered SECTION ("## 7.", "### 7.4 ...", "## 12 ...")?
has_section() {
  local file=$1 sec=${2//./\\.}
  grep -qE "^#+ +(§ *)?${sec}(\.? |\.?$)" "$file"
}

# check_ref WHERE REF BASE...: REF is `NAME.md` or `NAME.md §N`; the file is looked for under each BASE.
check_ref() {
  local where=$1 ref=$2; shift 2
  local name=${ref%% *} sec="" target="" b
  [[ $ref == *§* ]] && sec=${ref##*§}
  for b in "$@"; do
    if [[ -f $b/$name ]]; then target=$b/$name; break; fi
  done
  if [[ -z $target ]]; then
    fail "$where" "no such document: $name"
  elif [[ -n $sec ]] && ! has_section "$target" "$sec"; then
    fail "$where" "$name has no section §$sec"
  fi
}

# 2. `docs/NAME.md [§N]` anywhere, resolved from the repository root.
while IFS= read -r hit; do
  file=${hit%%:*}; rest=${hit#*:}; line=${rest%%:*}; ref=${rest#*:}
  check_ref "$file:$line" "${ref#docs/}" docs
done < <(grep -noHE 'docs/[A-Za-z0-9_-]+\.md( ?§ ?[0-9]+(\.[0-9]+)*)?' "${text_files[@]}" 2>/dev/null |
  sed -E 's/ ?§ ?/ §/')

# 3. Inside docs/: bare `NAME.md [§N]` (a link target or a mention), resolved in docs/ then the root.
doc_files=()
for f in "${text_files[@]}"; do [[ $f == docs/*.md ]] && doc_files+=("$f"); done
if ((${#doc_files[@]})); then
  while IFS= read -r hit; do
    file=${hit%%:*}; rest=${hit#*:}; line=${rest%%:*}; ref=${rest#*:}
    [[ $ref =~ ^[A-Za-z0-9_-] ]] || ref=${ref:1}  # drop the character matched before the name
    check_ref "$file:$line" "$ref" docs .
  done < <(grep -noHE '(^|[^A-Za-z0-9_/.-])[A-Za-z0-9_-]+\.md( ?§ ?[0-9]+(\.[0-9]+)*)?' "${doc_files[@]}" |
    sed -E 's/ ?§ ?/ §/')
fi

# 4. The index: every file and folder directly in docs/ has its line in docs/README.md.
if [[ -f docs/README.md ]]; then
  declare -A listed=()
  for f in "${files[@]}"; do
    [[ $f == docs/* && $f != docs/README.md && -e $f ]] || continue
    entry=${f#docs/}
    [[ $entry == */* ]] && entry=${entry%%/*}/
    [[ -n ${listed[$entry]:-} ]] && continue
    listed[$entry]=1
    grep -qF "]($entry)" docs/README.md || fail "docs/README.md" "the index has no line for docs/$entry"
  done
elif ((${#doc_files[@]})); then
  fail "docs/README.md" "missing: docs/ needs its index"
fi

if ((status)); then
  echo "check-doc-refs: fix the references above (documents live in docs/; see docs/contributing.md)" >&2
fi
exit $status
