#!/usr/bin/env bash
# docs_check: the project explains itself from a clone.
#
#   docs_check.sh SOURCE_DIR
#
# Fails (exit 1) if
#  * docs/METHOD.md, the project's method document, is missing or lacks any of
#    its section headings "## §1." … "## §10." (code comments cite them as
#    "METHOD §n");
#  * any file of the repository (git ls-files; without git, every file under
#    SOURCE_DIR except .git/ and build*/) still points to documents outside
#    the repository: the parent directory's shared/ folder or its SPEC file;
#  * README.md is larger than 15 KB (15360 bytes): the README is the front
#    page, the rest lives under docs/;
#  * a relative Markdown link in README.md, docs/*.md, tests/README.md or
#    bench/results/README.md
#    — `[text](path)` or `[text](path#anchor)` — names a file or folder that
#    does not exist (relative to the document; the anchor is not checked;
#    http(s):, mailto: and pure `#anchor` links are skipped).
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

readme_max=15360
if [ -f README.md ]; then
    size=$(wc -c < README.md | tr -d ' ')
    if [ "$size" -gt "$readme_max" ]; then
        echo "docs_check: README.md is $size bytes, more than $readme_max (move text to docs/)" >&2
        fail=1
    fi
else
    echo "docs_check: README.md is missing" >&2
    fail=1
fi

# Relative links: every `](target)` of the documents, outside code spans and
# fenced blocks; the target up to a space (a title) or the closing ')'.
docs=$(ls README.md docs/*.md tests/README.md bench/results/README.md 2>/dev/null)
broken=$(for f in $docs; do
    awk '
        /^[[:space:]]*```/ { fence = !fence; next }
        fence { next }
        {
            line = $0
            gsub(/`[^`]*`/, "", line)          # code spans are not links
            while (match(line, /\]\([^) ]+/)) {
                t = substr(line, RSTART + 2, RLENGTH - 2)
                line = substr(line, RSTART + RLENGTH)
                print NR "\t" t
            }
        }' "$f" | while IFS="$(printf '\t')" read -r n t; do
        case $t in
        http://* | https://* | mailto:* | \#*) continue ;;
        esac
        path=${t%%#*}
        [ -n "$path" ] || continue
        dir=$(dirname "$f")
        [ -e "$dir/$path" ] || echo "$f:$n: $t"
    done
done)
if [ -n "$broken" ]; then
    echo "docs_check: relative links to files that do not exist:" >&2
    printf '%s\n' "$broken" >&2
    fail=1
fi

# every key of the scene schema (host/scene/schema.c) is in SCENE_FORMAT.md's
# "Every key at a glance"
glance=$(sed -n '/^## Every key at a glance/,/^## /p' "$root/docs/SCENE_FORMAT.md")
for k in $(grep -o '{ "[a-z_0-9]*", &' "$root/host/scene/schema.c" | sed 's/{ "\(.*\)", &/\1/' | sort -u); do
    printf '%s\n' "$glance" | grep -qw -- "$k" || {
        echo "docs_check: scene key '$k' (host/scene/schema.c) is not in SCENE_FORMAT.md's \"Every key at a glance\"" >&2
        fail=1
    }
done

# every tool a bench script checks for ("for tool in jq gnuplot") is one the
# install script installs (gnuplot: gnuplot-nox, with --bench)
for t in $(sed -n 's/^for tool in \(.*\); do$/\1/p' "$root"/bench/*.sh | tr ' ' '\n' | sort -u); do
    case $t in awk | sed | sort) continue ;; gnuplot) pkg=gnuplot-nox ;; *) pkg=$t ;; esac   # base tools: always there
    grep -q "$pkg" "$root/.ci/install-deps.sh" || {
        echo "docs_check: bench scripts need $t, which .ci/install-deps.sh does not install ($pkg)" >&2
        fail=1
    }
done

[ "$fail" = 0 ] && echo "docs_check: ok ($doc has §1–§10; no file points to $p1 or $p2; README.md ≤ $readme_max bytes; every relative link in README.md, docs/*.md, tests/README.md and bench/results/README.md resolves)"
exit "$fail"
