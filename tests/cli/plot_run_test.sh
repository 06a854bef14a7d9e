#!/usr/bin/env bash
# `law plot-run DIR` draws a run's metrics (docs/ARCHITECTURE.md, "Metrics"):
# four PNGs from a small fixture, a plot skipped (not failed) when its file or
# fields are missing, and a malformed line an error naming file:line.
# Usage: plot_run_test.sh PATH/TO/law
source "$(dirname "$0")/lib.sh"
# png_size FILE: "WIDTHxHEIGHT" from the IHDR chunk.
png_size() { echo "$(od -An -tu1 -j16 -N8 "$1" | awk '{ printf "%dx%d", $3 * 256 + $4, $7 * 256 + $8 }')"; }

R="$DIR/run"
mkdir -p "$R/metrics"
for i in 0 1 2 3 4 5; do
  t=$((1700000000 + i))
  loss=$([ $i -lt 2 ] && echo null || echo "0.$((9 - i))")
  phase=$([ $i -lt 2 ] && echo collect || echo train)
  echo "{\"t\":$t.5,\"rss_mb\":800,\"process\":\"learner\",\"iteration\":$((i / 3)),\"beta\":0.$((9 - i)),\"phase\":\"$phase\",\"policy_version\":$((i / 3)),\"ingest_steps_per_s\":$((20 + i)),\"train_samples_per_s\":$((i * 100)),\"loss\":$loss,\"actors\":{\"0\":{\"steps_per_s\":10}}}" >> "$R/metrics/learner.jsonl"
  for a in 0 1; do
    echo "{\"t\":$t.2,\"rss_mb\":500,\"process\":\"actor-$a\",\"actor_id\":$a,\"iteration\":0,\"steps_per_s\":$((10 + a + i))}" >> "$R/metrics/actor-$a.jsonl"
  done
done
printf '{"t":1700000001,"rss_mb":500,"process":"actor-1","steps_' >> "$R/metrics/actor-1.jsonl"  # being written
echo 'not JSON' > "$R/metrics/actor-2.jsonl.bak"  # not an actor file: ignored
for v in 1 2 3; do
  echo "{\"t\":1700000$v,\"policy_version\":$v,\"iteration\":$v,\"split\":\"val_seen\",\"episodes\":10,\"sr\":0.$v,\"spl\":0.$v,\"ndtw\":0.$((v + 3))}" >> "$R/eval.jsonl"
done

"$LAW" plot-run "$R" > "$DIR/out.txt" 2> "$DIR/err.txt"
check "plot-run exits 0" "[ $? -eq 0 ]"
for p in throughput loss iteration eval; do
  check "$p.png is written and listed" "grep -qx 'wrote $R/plots/$p.png' $DIR/out.txt"
  check "$p.png is a 900x450 PNG" "[ \"\$(png_size $R/plots/$p.png)\" = 900x450 ]"
done
check "the line being written is skipped with a message" "grep -q 'actor-1.jsonl: skipped a last line' $DIR/err.txt"

# The throughput plot holds one line per actor: a third actor changes the image.
cp "$R/plots/throughput.png" "$DIR/two_actors.png"
sed 's/actor-1/actor-7/; s/"steps_per_s":1/"steps_per_s":3/' "$R/metrics/actor-1.jsonl" | head -6 > "$R/metrics/actor-7.jsonl"
"$LAW" plot-run "$R" > /dev/null 2>&1
check "a third actor's series changes throughput.png" "! cmp -s $R/plots/throughput.png $DIR/two_actors.png"

# Missing files and fields skip their plots.
M="$DIR/missing"
mkdir -p "$M/metrics"
echo '{"t":1700000000,"process":"learner","iteration":0}' > "$M/metrics/learner.jsonl"
echo '{"t":1700000001,"process":"learner","iteration":1}' >> "$M/metrics/learner.jsonl"
"$LAW" plot-run "$M" > "$DIR/out2.txt" 2> "$DIR/err2.txt"
check "missing files and fields are not an error" "[ $? -eq 0 ]"
check "only iteration.png is written" "[ \"\$(cat $DIR/out2.txt)\" = 'wrote $M/plots/iteration.png' ] && [ \$(ls $M/plots | wc -l) -eq 1 ]"
check "a missing loss field is reported" "grep -q 'skipped loss.png: no learner loss values' $DIR/err2.txt"
check "a missing eval.jsonl is reported" "grep -q 'no $M/eval.jsonl' $DIR/err2.txt && grep -q 'skipped eval.png' $DIR/err2.txt"

# A malformed line is an error naming file:line.
printf '{"policy_version":4,"sr":0.5}\n{"policy_version":5,"sr":}\n' >> "$R/eval.jsonl"
"$LAW" plot-run "$R" > "$DIR/out3.txt" 2> "$DIR/err3.txt"
check "a malformed line exits 1" "[ $? -eq 1 ]"
check "the error names eval.jsonl:5" "grep -q '^error: .*$R/eval.jsonl:5: not valid JSON' $DIR/err3.txt"
"$LAW" plot-run "$DIR/nothing" > /dev/null 2> "$DIR/err4.txt"
check "a run directory that does not exist is an error" "[ $? -eq 1 ] && grep -q 'nothing.* is not a directory' $DIR/err4.txt"
finish plot_run_test
