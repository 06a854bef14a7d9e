#!/usr/bin/env bash
# docs/RESULTS.md regenerates from the repository alone: `law experiment-report`
# on the committed pack (docs/results/law-vs-goal: per-episode results, train
# logs, the learner's throughput, derived.json in place of the datasets, which
# are not in the repository) writes the same report, byte for byte, and the
# same set of pictures.
# Usage: results_regen_test.sh PATH/TO/law SOURCE_DIR
source "$(dirname "$0")/lib.sh"
SRC="$2"
PACK="$SRC/docs/results/law-vs-goal"
check "the pack is in the repository" "[ -s $PACK/summary.json ] && [ -s $PACK/derived.json ]"
mkdir -p "$DIR/docs/images/results"
# The data_dir the pack names is the machine's that ran the experiment: absent here, so derived.json is read.
"$LAW" experiment-report --summary "$PACK/summary.json" --out "$DIR/docs/RESULTS.md" --images "$DIR/docs/images/results" \
  --image-prefix images/results > "$DIR/report.log" 2>&1
check "law experiment-report on the pack" "[ -s $DIR/docs/RESULTS.md ]" || cat "$DIR/report.log"
check "the report is docs/RESULTS.md" "diff -u $SRC/docs/RESULTS.md $DIR/docs/RESULTS.md > $DIR/diff.txt"
[ -s "$DIR/diff.txt" ] && head -n 40 "$DIR/diff.txt"
check "the same pictures" "[ \"\$(cd $DIR/docs/images/results && ls *.png)\" = \"\$(cd $SRC/docs/images/results && ls *.png)\" ]"
finish results_regen_test
