#!/usr/bin/env bash
# scripts/check-doc-refs.sh on a copy of the documents: the copy as it is passes, and it fails
# naming the file when a page in docs/ has no line in docs/README.md, or a reference points at a
# page that does not exist (so doc_refs, which runs it on the tree, can fail).
set -u
root=${1:?usage: check_doc_refs_index.sh REPO_ROOT}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $1"; exit 1; }
check() { "$tmp/repo/scripts/check-doc-refs.sh" "$tmp/repo" >"$tmp/out" 2>&1; }
mkdir -p "$tmp/repo/scripts"
cp -r "$root/docs" "$root/README.md" "$tmp/repo/"
cp "$root/scripts/check-doc-refs.sh" "$tmp/repo/scripts/"
# Not a git checkout: the script lists the files with find.
check || fail "the copy as it is: $(cat "$tmp/out")"

# The page's name is never written out whole here: the check would read this file as citing it.
page=new-page
name=$page.md
printf '# A new page\n' >"$tmp/repo/docs/$name"
check && fail "a page missing from the index passed"
grep -qx "docs/README.md: the index has no line for docs/$name" "$tmp/out" || fail "wrong report: $(cat "$tmp/out")"
echo "| [$name]($name) | a new page |" >>"$tmp/repo/docs/README.md"
check || fail "the listed page still fails: $(cat "$tmp/out")"

printf 'See [gone.md](gone.md).\n' >>"$tmp/repo/docs/$name"
check && fail "a reference to a missing page passed"
grep -qx "docs/$name:2: no such document: gone.md" "$tmp/out" || fail "wrong report: $(cat "$tmp/out")"

rm "$tmp/repo/docs/README.md"
check && fail "docs/ without its index passed"
echo "ok"
