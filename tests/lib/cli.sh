# Shared by the CLI test scripts: a scratch folder, and expect().
# Set polmc before sourcing.
work=$(mktemp -d "${TMPDIR:-/tmp}/polmc-cli.XXXXXX")
trap 'chmod -R u+w "$work" 2>/dev/null; rm -rf "$work"' EXIT
cd "$work" || exit 1

n=0
failed=0
fail() {
  echo "FAIL [$n] $*"
  failed=$((failed + 1))
}

# expect [ENV=VALUE...] CODE SUBSTRING [lines=any] -- ARGS...
#   runs polmc ARGS, with the environment additions, in a clean output
#   folder out/; checks the exit code and that SUBSTRING is on stderr.  A
#   failure (CODE != 0) must also print exactly one line on stderr (unless
#   "lines=any": e.g. a build log follows), nothing on stdout, and leave no
#   file in out/ (no half-written output, no temporary).
expect() {
  local envs=()
  while [[ $1 == *=* && $1 != -* ]]; do envs+=("$1"); shift; done
  local code=$1 want=$2 anylines=0
  shift 2
  if [ "$1" = "lines=any" ]; then anylines=1; shift; fi
  shift
  n=$((n + 1))
  rm -rf out
  mkdir out
  local t0=$SECONDS
  env "${envs[@]}" "$polmc" "$@" >stdout 2>stderr
  local got=$?
  [ $((SECONDS - t0)) -le 2 ] || echo "note [$n]: $((SECONDS - t0)) s"
  local what="polmc $*"
  what=${what:0:300}
  if [ "$got" -ne "$code" ]; then
    fail "$what: exit $got, expected $code; stderr: $(head -c 300 stderr)"
    return
  fi
  if [ -n "$want" ] && ! grep -qF -- "$want" stderr; then
    fail "$what: stderr lacks '$want': $(head -c 300 stderr)"
    return
  fi
  if [ "$code" -ne 0 ] && [[ $want != usage:* ]]; then
    local lines
    lines=$(wc -l <stderr)
    [ "$anylines" -eq 1 ] || [ "$lines" -eq 1 ] ||
      fail "$what: $lines lines on stderr, expected one: $(head -c 600 stderr)"
    [ -s stdout ] &&
      fail "$what: printed on stdout although it failed: $(head -c 200 stdout)"
    local left
    left=$(ls -A out)
    [ -z "$left" ] || fail "$what: left files behind: $left"
  fi
}
