#!/usr/bin/env bash
# End-to-end check of the `law scene` commands: generate, map, render, and the
# errors a user gets for bad input. Usage: law_cli_test.sh PATH/TO/law
set -u
LAW="$1"
DIR=$(mktemp -d)
trap 'rm -rf "$DIR"' EXIT
fail=0
check() { if eval "$2"; then echo "ok: $1"; else echo "FAILED: $1"; fail=1; fi; }

"$LAW" scene gen --seed 12 --out "$DIR" --floors 2 > "$DIR/gen.txt"
check "gen writes glb and sidecar" "[ -s $DIR/house_12.glb ] && [ -s $DIR/house_12.semantics.json ]"
"$LAW" scene gen --seed 12 --out "$DIR/again" --floors 2 > /dev/null
check "gen is byte-identical for the same seed" "cmp -s $DIR/house_12.glb $DIR/again/house_12.glb"
"$LAW" scene map --scene "$DIR/house_12.glb" --out "$DIR/map.png" > "$DIR/map.txt"
check "map writes a PNG" "head -c 8 $DIR/map.png | od -An -tx1 | grep -q '89 50 4e 47'"
check "map builds the navmesh cache" "[ -s $DIR/house_12.navmesh ]"
check "map reports two floors" "grep -q '2 floor(s)' $DIR/map.txt"
"$LAW" scene render --scene "$DIR/house_12.glb" --out "$DIR/view.png" --width 64 --height 48 > "$DIR/render.txt"
check "render writes a PNG" "[ -s $DIR/view.png ]"
check "render reports its pose" "grep -q 'RGB | depth' $DIR/render.txt"

"$LAW" scene map --scene "$DIR/none.glb" --out "$DIR/x.png" 2> "$DIR/err1.txt"; rc=$?
check "missing scene exits non-zero" "[ $rc -ne 0 ]"
check "missing scene names the file" "grep -q 'none.glb' $DIR/err1.txt"
head -c 1000 "$DIR/house_12.glb" > "$DIR/trunc.glb"
"$LAW" scene render --scene "$DIR/trunc.glb" --out "$DIR/x.png" 2> "$DIR/err2.txt"; rc=$?
check "truncated scene exits non-zero with one error line" "[ $rc -ne 0 ] && [ \$(grep -c '^error:' $DIR/err2.txt) -eq 1 ]"
check "truncated scene says truncated" "grep -q 'truncated' $DIR/err2.txt"
"$LAW" scene render --scene "$DIR/house_12.glb" --out "$DIR/x.png" --position nan,0,0 2> "$DIR/err3.txt"; rc=$?
check "NaN position is refused" "[ $rc -ne 0 ] && grep -qi 'finite' $DIR/err3.txt"
"$LAW" scene gen --seed 1 --out "$DIR" --floors 3 2> /dev/null; rc=$?
check "floors out of range is refused" "[ $rc -ne 0 ]"

if [ $fail -ne 0 ]; then exit 1; fi
echo "law_cli_test: all checks passed"
