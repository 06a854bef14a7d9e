#!/usr/bin/env bash
# End to end on loopback: one law-learner, two law-actors and an evaluation
# actor complete two sync DAgger iterations, then (another run) two async ones.
# Every episode an actor finished is in the store exactly once; the weights each
# actor applied are ones the learner published (version and CRC); the eval
# actor's metrics reach RUN/eval.jsonl. Usage: service_e2e_test.sh BIN SRC
source "$(dirname "$0")/lib.sh"
make_dataset
D=61  # this test's DDS domain

for mode in sync async; do
  make_config "$DIR/$mode.yaml" "service: {mode: $mode, max_policy_lag: 0}"
  RUN="$DIR/$mode"
  if [ $mode = sync ]; then
    # Actors started before any learner wait, saying so every few seconds.
    for a in 0 1; do
      start actor$a-$mode "$BIN/law-actor" --config "$DIR/$mode.yaml" --run-dir "$RUN" --actor-id $a --domain $D --run "e2e_$mode"
    done
    check "an actor with no learner waits and says so" "wait_for $DIR/actor0-$mode.log 'waiting for the learner (no run control' 20"
  fi
  PORT=$((19530 + ${#mode}))  # this test's Prometheus port (sync 19534, async 19535; below the ephemeral range)
  start learner-$mode "$BIN/law-learner" --config "$DIR/$mode.yaml" --run-dir "$RUN" --domain $D --run "e2e_$mode" \
    --metrics-bind 127.0.0.1:$PORT
  if [ $mode = async ]; then
    for a in 0 1; do
      start actor$a-$mode "$BIN/law-actor" --config "$DIR/$mode.yaml" --run-dir "$RUN" --actor-id $a --domain $D --run "e2e_$mode"
    done
  fi
  start eval-$mode "$BIN/law-actor" --config "$DIR/$mode.yaml" --run-dir "$RUN" --actor-id 9 --domain $D --run "e2e_$mode" \
    --eval val_seen --eval-episodes 2
  [ $mode = sync ] && start top "$BIN/law" top --run "e2e_$mode" --domain $D --once --wait 5
  scrape() { curl -sf "http://127.0.0.1:$PORT/metrics" > "$DIR/scrape-$mode.txt" && grep -q '^law_actor_steps_per_s{actor="1"}' "$DIR/scrape-$mode.txt"; }
  ok=1; for _ in $(seq 1 100); do scrape && { ok=0; break; }; sleep 0.2; done
  check "$mode: the learner's Prometheus endpoint serves its metrics, per actor" \
    "[ $ok -eq 0 ] && grep -q '^law_stored ' $DIR/scrape-$mode.txt && grep -q '^law_policy_version ' $DIR/scrape-$mode.txt"
  wait_exit learner-$mode 240; rc=$?
  if [ $mode = sync ]; then
    wait_exit top 30; rc_top=$?
    check "law top shows the learner and both actors from the status topics" \
      "[ $rc_top -eq 0 ] && grep -q '^learner: iteration' $DIR/top.log && grep -qE '^ +0 ' $DIR/top.log && grep -qE '^ +1 ' $DIR/top.log"
  fi
  check "$mode: learner completes the schedule and exits 0" "[ $rc -eq 0 ]"
  for a in 0 1; do
    wait_exit actor$a-$mode 60; rc=$?
    check "$mode: actor $a flushes and exits 0 on the learner's stop" "[ $rc -eq 0 ] && grep -q 'every trajectory is durable' $DIR/actor$a-$mode.log"
  done
  wait_exit eval-$mode 120; rc=$?
  check "$mode: eval actor exits 0" "[ $rc -eq 0 ]"
  stats=$(stat_json "$RUN")
  n=$(echo "$stats" | json_get "['trajectories']")
  check "$mode: 2 checkpoints" "[ -e $RUN/checkpoints/ckpt-000002.law ]"
  check "$mode: each iteration stored at least update_size (8) episodes" \
    "echo '$stats' | python3 -c 'import json,sys; d=json.load(sys.stdin)[\"per_iteration\"]; sys.exit(0 if len(d)==2 and all(v>=8 for v in d.values()) else 1)'"
  check "$mode: no duplicates" "[ \"\$(echo '$stats' | json_get \"['duplicates']\")\" = 0 ]"
  sent=$(flushed_episodes "$DIR/actor0-$mode.log" "$DIR/actor1-$mode.log")
  check "$mode: every episode the actors finished ($sent) is stored, once ($n)" "[ $sent -eq $n ]"
  for a in 0 1; do
    mine=$(sed -n 's/.*every trajectory is durable (\([0-9]*\) episodes.*/\1/p' "$DIR/actor$a-$mode.log")
    check "$mode: actor $a's $mine episodes are its count in the store" \
      "[ \"\$(echo '$stats' | json_get \"['per_actor'].get('$a', 0)\")\" = '$mine' ]"
  done
  # Weights: every (version, crc) an actor applied was published by the learner.
  sed -n 's/.*published weights version \([0-9]*\) .*crc \([0-9a-f]*\)).*/\1 \2/p' "$DIR/learner-$mode.log" | sort -u > "$DIR/pub-$mode.txt"
  sed -n 's/.*applied weights version \([0-9]*\) (crc \([0-9a-f]*\)).*/\1 \2/p' "$DIR"/actor*-$mode.log | sort -u > "$DIR/applied-$mode.txt"
  check "$mode: versions 0, 1, 2 published" "[ \$(wc -l < $DIR/pub-$mode.txt) -eq 3 ]"
  check "$mode: actors applied only published weights" "[ -s $DIR/applied-$mode.txt ] && [ -z \"\$(comm -13 $DIR/pub-$mode.txt $DIR/applied-$mode.txt)\" ]"
  check "$mode: the eval actor's metrics of versions 1 and 2 are in eval.jsonl" \
    "python3 -c 'import json; v=sorted(json.loads(l)[\"policy_version\"] for l in open(\"$RUN/eval.jsonl\")); assert v==[1,2], v; [float(json.loads(l)[\"spl\"]) for l in open(\"$RUN/eval.jsonl\")]'"
  check "$mode: a metrics line per second from the learner and each actor" \
    "[ \$(wc -l < $RUN/metrics/learner.jsonl) -ge 2 ] && [ -s $RUN/metrics/actor-0.jsonl ] && [ -s $RUN/metrics/actor-1.jsonl ] && grep -q '\"lag_max\"' $RUN/metrics/learner.jsonl"
done
# Async: trajectories collected with older weights arrive after a new version;
# with max_policy_lag 0 they are stored but not trained on, and the log says how many.
check "async: the train log reports excluded stale records" "grep -q '\"excluded_stale\"' $DIR/async/train_log.jsonl"
check "sync: nothing is stale in sync mode" "! grep -q '\"excluded_stale\":[1-9]' $DIR/sync/train_log.jsonl"
finish service_e2e_test
