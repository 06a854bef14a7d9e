#!/usr/bin/env bash
# A hostile peer (tests/wire/hostile_peer.c: the IDL alone, no project code)
# joins a plain loopback run in an actor's partition and, during collection,
# sends one sample of every kind the learner must refuse: trajectories with 0
# steps, too many steps, a token out of range, too many tokens, progress 3e38
# and -0.5, an action 7, image bytes that do not fit, invalid UTF-8 in each
# string field; an actor status of wire version 99, with NaN steps/s, with
# state 42; evaluation results with an invalid UTF-8 split, a NaN SR, a TL of
# 1e300. The learner stays up, refuses and counts each kind, stores none of
# them, finishes with exit 0 and finite losses, and a --resume afterwards works.
# Usage: service_hostile_test.sh BIN SRC
source "$(dirname "$0")/lib.sh"
make_dataset
D=79
RUN=hostile_$$
CFG_ITERATIONS=2 CFG_UPDATE_SIZE=12 make_config "$DIR/cfg.yaml"
start L "$BIN/law-learner" --config "$DIR/cfg.yaml" --run-dir "$DIR/run" --domain $D --run $RUN
check "the learner waits for its first episodes" "wait_for $DIR/L.log 'collecting 12 episodes' 60"
RUNID=$(python3 -c "import json; print(json.load(open('$DIR/run/run.json'))['run_id'])")
read -r EP SCENE < <(python3 -c "import gzip, json; e = json.load(gzip.open('$DIR/ds/train/train.json.gz'))['episodes'][0]; print(e['episode_id'], e['scene_id'])")
start A0 "$BIN/law-actor" --config "$DIR/cfg.yaml" --run-dir "$DIR/run" --actor-id 0 --domain $D --run $RUN
check "the actor collects" "wait_for $DIR/A0.log 'collecting from draw' 60"
"$BIN/law-hostile-peer" $D $RUN 66 "$RUNID" "$EP" "$SCENE" 16 120 > "$DIR/peer.log" 2>&1
check "the peer sent its 17 samples" "[ \$? -eq 0 ] && [ \$(grep -c '^sent ' $DIR/peer.log) -eq 17 ]"
wait_exit L 300; rc=$?
check "the learner finishes the schedule and exits 0" "[ $rc -eq 0 ] && [ -e $DIR/run/checkpoints/ckpt-000002.law ]"
wait_exit A0 60
M="$DIR/run/metrics/learner.jsonl"
# What the learner counted, by kind (its last metrics line).
refused_kinds "$M" "$DIR/kinds.txt"
kind() { refused_kind "$DIR/kinds.txt" "$1"; }
# steps 2, tokens 2, progress 2, action 1, image 1, malformed 3 (protobuf refuses
# invalid UTF-8 in a record), wire_version 1, number 2 (NaN steps/s, state 42),
# text 1 (the split), metrics 2 (NaN SR, TL 1e300).
for k in "steps 2" "tokens 2" "progress 2" "action 1" "image 1" "malformed 3" "wire_version 1" "number 2" "text 1" "metrics 2"; do
  set -- $k
  check "refused $1: $2 (counted $(kind $1))" "[ \"$(kind $1)\" = $2 ]"
done
check "17 refusals in all" "[ \"$(kind total)\" = 17 ]"
check "each kind logged once for actor 66" \
  "[ \$(grep -c 'from actor 66 (steps)' $DIR/L.log) -eq 1 ] && [ \$(grep -c 'from actor 66 (metrics)' $DIR/L.log) -eq 1 ]"
check "the wire version is named, both ways" "grep -q 'actor status of wire version 99, this build speaks 2' $DIR/L.log"
check "law store stats: every stored record passes the training contract" \
  "[ \"\$(stat_json $DIR/run | json_get \"['unusable_records']\")\" = 0 ]"
check "nothing of actor 66 is stored" "[ \"\$(stat_json $DIR/run | json_get \"['per_actor'].get('66', 0)\")\" = 0 ]"
check "eval.jsonl holds no sample of it (and is valid JSON lines)" \
  "[ ! -e $DIR/run/eval.jsonl ] || python3 -c 'import json; [json.loads(l) for l in open(\"$DIR/run/eval.jsonl\")]'"
check "every loss is finite" \
  "python3 -c 'import json, math; l=[json.loads(x)[\"loss\"] for x in open(\"$DIR/run/train_log.jsonl\")]; assert len(l)==2 and all(math.isfinite(v) for v in l), l'"
check "no update was skipped and no weights restored" \
  "python3 -c 'import json; r=[json.loads(x) for x in open(\"$DIR/run/train_log.jsonl\")]; assert all(x[\"skipped_updates\"]==0 and not x[\"weights_restored\"] for x in r)'"
# A resume afterwards, one iteration more: the store holds no record it cannot use.
start L2 "$BIN/law-learner" --config "$DIR/cfg.yaml" --run-dir "$DIR/run" --domain $D --run $RUN --resume \
  --set dagger.iterations=3
start A1 "$BIN/law-actor" --config "$DIR/cfg.yaml" --run-dir "$DIR/run" --actor-id 0 --domain $D --run $RUN
wait_exit L2 300; rc=$?
check "--resume trains the next iteration and exits 0" "[ $rc -eq 0 ] && [ -e $DIR/run/checkpoints/ckpt-000003.law ]"
wait_exit A1 60
check_exactly_once "$DIR/run" "$DIR/A0.log" "$DIR/A1.log"
echo "figures: $(tr '\n' ' ' < "$DIR/kinds.txt")"
finish service_hostile_test
