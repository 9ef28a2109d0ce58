#!/bin/bash
# The README's commands: every command line it quotes is checked.
#   readme_commands.sh POLMC SOURCE_DIR
# * The two quick-start commands: the test command must be exactly what
#   .ci/run runs, and the first must end in `./build/polmc run`, which is
#   run here with the polmc under test (the built-in scene; it must print
#   the table and exit 0).  The install and build steps are what CI itself
#   runs before this test.
# * The command summary: for every `polmc SUBCOMMAND ...` line, that
#   subcommand's `--help` must exit 0 (so no documented command is missing),
#   and `polmc --help` / `polmc --version` too.
# * The example scene (the ```json block of "Scene files") must be accepted
#   by `polmc scene` as it stands.
# Deterministic: it fails only when the README and the program disagree.
set -u
polmc=$(realpath "$1")
src=$(realpath "$2")
readme=$src/README.md
[ -x "$polmc" ] && [ -f "$readme" ] || { echo "usage: $0 POLMC SOURCE_DIR"; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
ok() { echo "ok   $*"; }

# ---- the quick start ----------------------------------------------------------
mapfile -t quick < <(grep -E '^    sh \.ci/install-deps\.sh' "$readme" | sed 's/^    //')
[ "${#quick[@]}" -eq 2 ] || fail "the README quotes ${#quick[@]} quick-start commands, not 2"
if [ "${#quick[@]}" -ge 2 ]; then
    if grep -qxF "${quick[1]}" "$src/.ci/run"; then ok "the test command is the one .ci/run runs"
    else fail "the README's test command is not in .ci/run: ${quick[1]}"; fi
    last=${quick[0]##*&& }
    if [ "$last" = "./build/polmc run" ]; then
        if (cd "$work" && "$polmc" run > run.out 2> run.err) && grep -q "E polarized" "$work/run.out"; then
            ok "the quick start's '$last' runs and prints the table"
        else
            fail "'$last' failed: $(head -3 "$work/run.err")"
        fi
    else
        fail "the first quick-start command does not end in ./build/polmc run: $last"
    fi
fi

# ---- the command summary --------------------------------------------------------
mapfile -t subs < <(sed -n '/^## Command line/,/^## /p' "$readme" | grep -E '^    polmc ' |
                    grep -oE 'polmc [a-z|-]+' | awk '{ print $2 }' | sort -u)
[ "${#subs[@]}" -ge 4 ] || fail "the command summary lists only ${#subs[@]} commands"
for sub in "${subs[@]}"; do
    case $sub in
    --help | --version) args=("$sub") ;;
    run\|check\|scene) continue ;;   # the per-command --help line, checked through the others
    devices) args=(devices) ;;
    *) args=("$sub" --help) ;;
    esac
    # (`polmc devices` without an OpenCL device prints a note and exits 0 too)
    "$polmc" "${args[@]}" > "$work/h.out" 2>&1
    rc=$?
    if [ "$rc" -eq 0 ]; then ok "polmc ${args[*]}"
    else fail "polmc ${args[*]}: exit status $rc: $(head -2 "$work/h.out")"; fi
done

# ---- the example scene ----------------------------------------------------------
sed -n '/^## Scene files/,/^## /p' "$readme" | sed -n '/^```json$/,/^```$/p' | sed '1d;$d' > "$work/example.json"
if [ -s "$work/example.json" ] && "$polmc" scene "$work/example.json" > "$work/scene.out" 2> "$work/scene.err"; then
    ok "the README's example scene is accepted"
else
    fail "the README's example scene: $(head -2 "$work/scene.err")"
fi

echo "readme_commands: $fails failed"
[ "$fails" -eq 0 ]
