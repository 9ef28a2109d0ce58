#!/usr/bin/env bash
# docs_check: the project explains itself from a clone (issue 11 item 13).
#
#   docs_check.sh SOURCE_DIR
#
# Fails (exit 1) if
#  * docs/METHOD.md, the project's method document, is missing or lacks any of
#    its section headings "## §1." … "## §10." (code comments cite them as
#    "METHOD §n");
#  * any file of the repository (git ls-files; without git, every file under
#    SOURCE_DIR except .git/ and build*/) still points to documents outside
#    the repository: the parent directory's shared/ folder or its SPEC file.
# The patterns are assembled from pieces so that this script does not match
# itself.
set -u
root=${1:-.}
cd "$root" || { echo "docs_check: cannot enter $root" >&2; exit 2; }
fail=0

doc=docs/METHOD.md
if [ ! -f "$doc" ]; then
    echo "docs_check: $doc is missing" >&2
    fail=1
else
    for n in 1 2 3 4 5 6 7 8 9 10; do
        if ! grep -q "^## §$n\. " "$doc"; then
            echo "docs_check: $doc has no heading '## §$n. …'" >&2
            fail=1
        fi
    done
fi

dotdot='..'
p1="$dotdot/shared"
p2="shared/""SPEC"
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
    files=$(git ls-files)
else
    files=$(find . -type f -not -path './.git/*' -not -path './build*' | sed 's|^\./||')
fi
hits=$(printf '%s\n' "$files" | while IFS= read -r f; do
    [ -f "$f" ] || continue
    grep -nIF -e "$p1" -e "$p2" -- "$f" /dev/null
done)
if [ -n "$hits" ]; then
    echo "docs_check: files that point outside the repository (use docs/METHOD.md):" >&2
    printf '%s\n' "$hits" >&2
    fail=1
fi

[ "$fail" = 0 ] && echo "docs_check: ok ($doc has §1–§10; no file points to $p1 or $p2)"
exit "$fail"
