#!/usr/bin/env bash
# A stuck actor (SIGSTOP mid-collection: alive, silent) does not hang a sync
# iteration: the learner reports it silent after 3 s and goes on with the other
# actor; when it is continued (SIGCONT) it is reported back, delivers what it
# held, and the run ends with every episode stored exactly once.
# Usage: service_stuck_actor_test.sh BIN SRC
source "$(dirname "$0")/lib.sh"
make_dataset
D=64
# Long enough that the stopped actor is continued well before the end (one
# continued after the learner has exited would wait for it: see RELIABILITY).
CFG_ITERATIONS=4 CFG_UPDATE_SIZE=16 make_config "$DIR/cfg.yaml" "service: {resend_seconds: 2, drain_seconds: 30}"
start L "$BIN/law-learner" --config "$DIR/cfg.yaml" --run-dir "$DIR/run" --domain $D --run stuck
for a in 0 1; do
  start A$a "$BIN/law-actor" --config "$DIR/cfg.yaml" --run-dir "$DIR/run" --actor-id $a --domain $D --run stuck
done
check "actor 1 collects" "wait_for $DIR/A1.log 'collecting from draw' 120"
kill -STOP "${PIDS[A1]}"
t0=$(date +%s.%N)
check "the learner reports actor 1 silent" "wait_for $DIR/L.log 'actor 1 silent for 3 s' 20"
check "iteration 0 is trained without it" "wait_for $DIR/L.log 'iteration 0: trained on' 120"
t1=$(date +%s.%N)
waited=$(python3 -c "print(round($t1 - $t0, 1))")
# The learner's own record of the wait: from iteration 0's last episode to training.
drained=$(python3 -c "import json; print(round(json.loads(open('$DIR/run/train_log.jsonl').readline())['drain_seconds'], 1))")
check "it trained well inside service.drain_seconds = 30 (drain ${drained} s, ${waited} s after the stop)" \
  "python3 -c 'assert $drained < 10'"
kill -CONT "${PIDS[A1]}"
check "actor 1 is reported back" "wait_for $DIR/L.log 'actor 1 is back' 30"
wait_exit L 240; rc=$?
check "the run completes" "[ $rc -eq 0 ] && [ -e $DIR/run/checkpoints/ckpt-000004.law ]"
wait_exit A0 60; r0=$?; wait_exit A1 60; r1=$?
check "both actors flush and exit 0" "[ $r0 -eq 0 ] && [ $r1 -eq 0 ]"
check_exactly_once "$DIR/run" "$DIR/A0.log" "$DIR/A1.log"
check "the stuck actor's episodes are in the store" "[ \"\$(echo '$stats' | json_get \"['per_actor'].get('1', 0)\")\" -gt 0 ]"
echo "figures: iteration 0 trained ${waited} s after actor 1 stopped (drain ${drained} s); stored $n of $sent, duplicates 0"
finish service_stuck_actor_test
