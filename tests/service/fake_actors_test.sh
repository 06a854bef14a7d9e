#!/usr/bin/env bash
# 10,000 fake actors (a plain-mode stranger: law-wire-check fake-actors, one
# status each, each from a writer in its own actor-<id> partition, so every one
# speaks for itself) join a plain loopback run during collection. The learner
# stays bounded: its registry holds at most 4,096 actors, evicting the silent
# first, it keeps at most 1,024 ack writers, and its RSS grows by at most
# 150 MB (26 MB measured). A real actor that joins after them is admitted, acked and collects;
# the run finishes with exit 0 and its seqs are stored 0..n-1 exactly once.
# Usage: fake_actors_test.sh BIN SRC
source "$(dirname "$0")/lib.sh"
make_dataset
D=86
RUN=fakes_$$
CFG_ITERATIONS=2 CFG_UPDATE_SIZE=16 make_config "$DIR/cfg.yaml"
start L "$BIN/law-learner" --config "$DIR/cfg.yaml" --run-dir "$DIR/run" --domain $D --run $RUN
check "the learner waits for its first episodes" "wait_for $DIR/L.log 'collecting 16 episodes' 60"
RUNID=$(python3 -c "import json; print(json.load(open('$DIR/run/run.json'))['run_id'])")
rss_mb() { awk '/^VmRSS/ { print int($2 / 1024) }' "/proc/${PIDS[L]}/status"; }
before=$(rss_mb)
"$BIN/law-wire-check" --domain $D --run $RUN fake-actors --count 10000 --first-id 1000 --run-id "$RUNID" \
  > "$DIR/fakes.log" 2>&1
rc=$?
check "the stranger sent 10,000 statuses, each from its own partition" \
  "[ $rc -eq 0 ] && grep -q '^fake actors: 10000 statuses sent' $DIR/fakes.log"
after=$(rss_mb)
echo "learner RSS: $before MB before the fakes, $after MB after ($(tail -1 "$DIR/fakes.log"))"
check "the learner's RSS grew by at most 150 MB ($before -> $after MB)" "[ $((after - before)) -le 150 ]"
joined=$(grep -c 'actor [0-9]* joined' "$DIR/L.log")
check "the learner registered fakes ($joined joins) and kept running" "[ $joined -ge 4096 ] && kill -0 ${PIDS[L]}"
# A real actor, after them: admitted once the fakes fall silent (3 s), acked, collecting.
start A0 "$BIN/law-actor" --config "$DIR/cfg.yaml" --run-dir "$DIR/run" --actor-id 0 --domain $D --run $RUN
check "the real actor is admitted and acked, and collects" \
  "wait_for $DIR/L.log 'actor 0 joined' 60 && wait_for $DIR/A0.log 'collecting from draw' 120"
wait_exit L 300
rc=$?
check "the learner finishes the schedule and exits 0" "[ $rc -eq 0 ] && [ -e $DIR/run/checkpoints/ckpt-000002.law ]"
wait_exit A0 90
rc=$?
check "the actor exits 0 after the learner's stop" "[ $rc -eq 0 ] && grep -q 'every trajectory is durable' $DIR/A0.log"
check "the registry stayed within 4,096 actors (the learner's metrics)" \
  "python3 -c 'import json; l=[json.loads(x) for x in open(\"$DIR/run/metrics/learner.jsonl\")]; n=max(len(x[\"actors\"]) for x in l); print(\"most actors in a metrics line:\", n); assert 0 < n <= 4096'"
check_exactly_once "$DIR/run" "$DIR/A0.log"
"$BIN/law" store list --run-dir "$DIR/run" > "$DIR/list.txt"
check "actor 0's seqs are stored 0..n-1 without a gap, and no fake's" \
  "[ \$(awk '!/^#/ && \$3 != 0' $DIR/list.txt | wc -l) -eq 0 ] && seqs_gapless $DIR/list.txt 0"
finish fake_actors_test
