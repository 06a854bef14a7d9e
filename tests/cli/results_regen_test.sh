#!/usr/bin/env bash
# docs/RESULTS.md regenerates from the repository alone: `law experiment-report`
# on the committed pack (docs/results/law-vs-goal: per-episode results, train
# logs, the learner's throughput, derived.json in place of the datasets, which
# are not in the repository) writes the same report, byte for byte, and every
# picture it links is committed.
# Usage: results_regen_test.sh PATH/TO/law SOURCE_DIR
source "$(dirname "$0")/lib.sh"
SRC="$2"
PACK="$SRC/docs/results/law-vs-goal"
check "the pack is in the repository" "[ -s $PACK/summary.json ] && [ -s $PACK/derived.json ]"
mkdir -p "$DIR/docs/images/results"
# The data_dir the pack names is the machine's that ran the experiment: absent here, so derived.json is read.
# From the source directory with the relative path the experiment script passes, as the report names it.
(cd "$SRC" && "$LAW" experiment-report --summary docs/results/law-vs-goal/summary.json --out "$DIR/docs/RESULTS.md" \
  --images "$DIR/docs/images/results" --image-prefix images/results) > "$DIR/report.log" 2>&1
check "law experiment-report on the pack" "[ -s $DIR/docs/RESULTS.md ]"
[ -s "$DIR/docs/RESULTS.md" ] || tail -n 5 "$DIR/report.log"
check "the report is docs/RESULTS.md" "diff -u $SRC/docs/RESULTS.md $DIR/docs/RESULTS.md > $DIR/diff.txt"
[ -s "$DIR/diff.txt" ] && head -n 40 "$DIR/diff.txt"
# Every picture the report links is in the repository; those drawn here (the example
# maps need the scenes, which are not) are among them.
check "every picture RESULTS.md links is committed" \
  "(for f in \$(grep -o 'images/results/[A-Za-z0-9_.-]*\\.png' $SRC/docs/RESULTS.md); do [ -s $SRC/docs/\$f ] || exit 1; done)"
check "the pictures drawn from the pack are ones the report links" \
  "(for f in \$(cd $DIR/docs/images/results && ls *.png); do grep -q \"images/results/\$f\" $SRC/docs/RESULTS.md || exit 1; done)"
finish results_regen_test
