#!/usr/bin/env bash
# A committed experiment report regenerates from the repository alone: `law
# experiment-report` on its committed pack (per-episode results, train logs, the
# learner's throughput, derived.json in place of the datasets, which are not in
# the repository) writes the same report, byte for byte, and every picture it
# links is committed.
# Usage: results_regen_test.sh PATH/TO/law SOURCE_DIR PACK REPORT IMAGES
#   PACK and REPORT relative to SOURCE_DIR, IMAGES relative to REPORT's directory
#   (as the report links them), e.g. docs/results/wide-stop docs/results/wide-stop/RESULTS.md images
source "$(dirname "$0")/lib.sh"
SRC="$2"
PACK_REL="$3" REPORT_REL="$4" IMAGES="$5"
PACK="$SRC/$PACK_REL"
REPORT_DIR="$(dirname "$REPORT_REL")"
check "the pack is in the repository ($PACK_REL)" "[ -s $PACK/summary.json ] && [ -s $PACK/derived.json ]"
mkdir -p "$DIR/$REPORT_DIR/$IMAGES"
# The data_dir the pack names is the machine's that ran the experiment: absent here, so derived.json is read.
# From the source directory with the relative path the experiment script passes, as the report names it.
(cd "$SRC" && "$LAW" experiment-report --summary "$PACK_REL/summary.json" --out "$DIR/report.md" \
  --images "$DIR/$REPORT_DIR/$IMAGES" --image-prefix "$IMAGES") > "$DIR/report.log" 2>&1
check "law experiment-report on the pack" "[ -s $DIR/report.md ]"
[ -s "$DIR/report.md" ] || tail -n 5 "$DIR/report.log"
check "the report is $REPORT_REL" "diff -u $SRC/$REPORT_REL $DIR/report.md > $DIR/diff.txt"
[ -s "$DIR/diff.txt" ] && head -n 40 "$DIR/diff.txt"
# Every picture the report links is in the repository; those drawn here (the example
# maps need the scenes, which are not) are among them.
check "every picture $REPORT_REL links is committed" \
  "(for f in \$(grep -o '$IMAGES/[A-Za-z0-9_.-]*\\.png' $SRC/$REPORT_REL); do [ -s $SRC/$REPORT_DIR/\$f ] || exit 1; done)"
check "the pictures drawn from the pack are ones the report links" \
  "(for f in \$(cd $DIR/$REPORT_DIR/$IMAGES && ls *.png); do grep -q \"$IMAGES/\$f\" $SRC/$REPORT_REL || exit 1; done)"
finish results_regen_test
