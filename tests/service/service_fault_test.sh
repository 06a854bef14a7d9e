#!/usr/bin/env bash
# Faults (the LAW_CRASH_AT seam SIGKILLs a process at a named point):
#  1. an actor killed right after sending a trajectory, restarted: the run goes
#     on, the restarted actor continues after what the learner holds of it;
#  2. the learner killed mid-ingest (right after an append), then mid-training,
#     each time resumed with --resume while the actors keep running: nothing the
#     actors held is lost, nothing is stored twice, the schedule continues from
#     the checkpoint;
#  3. malformed samples from a separate participant (garbage, wrong schema
#     version, NaN, oversized, unknown episode, another run's id) are refused
#     and counted, and the run is unharmed;
#  4. two runs with different names on one domain at once do not mix, and an
#     actor given SIGTERM flushes and exits 0.
# Usage: service_fault_test.sh BIN SRC
source "$(dirname "$0")/lib.sh"
make_dataset
D=62
make_config "$DIR/cfg.yaml" "service: {resend_seconds: 2}"
CFG_ITERATIONS=3 make_config "$DIR/long.yaml" "service: {resend_seconds: 2}" "checkpoints: {keep: 5}"

learner() { start "$1" "$BIN/law-learner" --config "$DIR/$2.yaml" --run-dir "$DIR/$3" --domain $D --run "$3" "${@:4}"; }
actor() { start "$1" "$BIN/law-actor" --config "$DIR/$2.yaml" --run-dir "$DIR/$3" --actor-id "$4" --domain $D --run "$3"; }

# --- 1. SIGKILL an actor mid-run; restart it.
learner L1 cfg akill
actor A0 cfg akill 0
LAW_CRASH_AT=actor.sent:3 actor A1 cfg akill 1
wait_exit A1 60; rc=$?
check "actor 1 was killed after its 3rd trajectory" "[ $rc -eq 137 ]"
actor A1b cfg akill 1
wait_exit L1 240; rc=$?
check "the run completes with the restarted actor" "[ $rc -eq 0 ] && [ -e $DIR/akill/checkpoints/ckpt-000002.law ]"
wait_exit A0 60; wait_exit A1b 60; rc=$?
check "the restarted actor flushes and exits 0" "[ $rc -eq 0 ]"
check "it continued from the learner's watermark" "grep -q 'collecting from draw [1-9]' $DIR/A1b.log"
check "nothing stored twice (actor kill)" "[ \"\$(stat_json $DIR/akill | json_get \"['duplicates']\")\" = 0 ]"

# --- 2. SIGKILL the learner mid-ingest and mid-training; resume it each time.
LAW_CRASH_AT=ingest.appended:5 learner L2 long lkill
actor B0 long lkill 0
actor B1 long lkill 1
wait_exit L2 60; rc=$?
check "learner killed mid-ingest (after its 5th append)" "[ $rc -eq 137 ]"
LAW_CRASH_AT=trainer.step:10 learner L2b long lkill --resume
wait_exit L2b 120; rc=$?
check "resumed learner killed mid-training" "[ $rc -eq 137 ] && grep -q 'trajectories stored, iteration' $DIR/L2b.log"
learner L2c long lkill --resume
wait_exit L2c 240; rc=$?
check "resumed again, the learner completes all 3 iterations" "[ $rc -eq 0 ] && [ -e $DIR/lkill/checkpoints/ckpt-000003.law ]"
wait_exit B0 60; r0=$?; wait_exit B1 60; r1=$?
check "both actors lived through both learner crashes and exit 0" "[ $r0 -eq 0 ] && [ $r1 -eq 0 ]"
check_exactly_once "$DIR/lkill" "$DIR/B0.log" "$DIR/B1.log"
check "the actors resent what the dead learner had not acked" "grep -q 'learner [0-9a-f]* of run' $DIR/B0.log && [ \$(grep -c 'learner [0-9a-f]* of run' $DIR/B0.log) -ge 3 ]"
check "the train log has iterations 0..2 once each" \
  "python3 -c 'import json; it=[json.loads(l)[\"iteration\"] for l in open(\"$DIR/lkill/train_log.jsonl\")]; assert sorted(set(it))==[0,1,2], it'"

# --- 3. Malformed samples during a run; 4. a second run at the same time.
# The malformed samples arrive while the learner waits for its first episodes.
learner L3 cfg bad
learner L4 cfg other
wait_for "$DIR/L3.log" "collecting 8 episodes" 60
RUNID=$(python3 -c "import json; print(json.load(open('$DIR/bad/run.json'))['run_id'])")
for kind in garbage schema nan oversized unknown-episode run; do
  "$BIN/law-wire-check" --domain $D --run bad inject --kind $kind --actor-id 77 --run-id "$RUNID" --seq 1 > "$DIR/inject-$kind.log" 2>&1
  check "injected $kind" "grep -q injected $DIR/inject-$kind.log"
done
# A sample claiming actor 77 from a writer in actor 78's partition (what DDS
# Security stops one identity from doing in another's name; here plain).
"$BIN/law-wire-check" --domain $D --run bad inject --kind valid --actor-id 77 --partition actor-78 --run-id "$RUNID" \
  --seq 2 --episode "$(python3 -c "import gzip, json; print(json.load(gzip.open('$DIR/ds/train/train.json.gz'))['episodes'][0]['episode_id'])")" \
  > "$DIR/inject-identity.log" 2>&1
check "injected a valid record in another actor's partition" "grep -q injected $DIR/inject-identity.log"
actor C0 cfg bad 0
actor C4 cfg other 0
actor C5 cfg other 1
# SIGTERM to a collecting actor: it finishes its episodes, flushes, exits 0.
wait_for "$DIR/C5.log" "collecting from draw" 60
kill -TERM "${PIDS[C5]}"
wait_exit C5 60; rc=$?
check "SIGTERM: the actor flushes and exits 0" \
  "[ $rc -eq 0 ] && grep -q 'signal: finishing' $DIR/C5.log && grep -q 'every trajectory is durable' $DIR/C5.log"
wait_exit L3 240; rc=$?
check "the run with malformed samples completes" "[ $rc -eq 0 ]"
# One kind each: garbage (malformed), schema, NaN (number), oversized, episode, run, identity.
for reason in malformed schema number oversized episode run identity; do
  check "refused ($reason) and logged once" "[ \$(grep -c 'refused a trajectory from actor 77 ($reason)' $DIR/L3.log) -eq 1 ]"
done
check "all 7 refusals counted, by kind" "grep -q '\"refused\":7' $DIR/bad/metrics/learner.jsonl && grep -q '\"schema\":1' $DIR/bad/metrics/learner.jsonl"
check "schema version and NaN named in the refusals" "grep -q 'schema version' $DIR/L3.log && grep -qi 'nan\\|finite' $DIR/L3.log"
check "nothing of actor 77 is stored" "[ \"\$(stat_json $DIR/bad | json_get \"['per_actor'].get('77', 0)\")\" = 0 ]"
wait_exit L4 240; rc=$?
check "the other run completes alongside" "[ $rc -eq 0 ]"
wait_exit C0 60; wait_exit C4 60
id_bad=$RUNID
id_other=$(python3 -c "import json; print(json.load(open('$DIR/other/run.json'))['run_id'])")
check "each run's store holds only its own run id" \
  "! \"$BIN/law\" store list --run-dir $DIR/bad | grep -v '^#' | grep -q $id_other && ! \"$BIN/law\" store list --run-dir $DIR/other | grep -v '^#' | grep -q $id_bad"
check "no refusals in the other run (it never saw the injected samples)" "! grep -q 'refused a trajectory' $DIR/L4.log"
finish service_fault_test
