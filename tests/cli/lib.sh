# Sourced by the CLI tests: LAW (the binary, $1), a scratch DIR removed on exit,
# check NAME CONDITION (prints ok/FAILED and records a failure), and finish NAME.
set -u
LAW="$1"
DIR=$(mktemp -d)
trap 'rm -rf "$DIR"' EXIT
fail=0
check() { if eval "$2"; then echo "ok: $1"; else echo "FAILED: $1"; fail=1; fi; }
finish() {
  if [ $fail -ne 0 ]; then exit 1; fi
  echo "$1: all checks passed"
}
