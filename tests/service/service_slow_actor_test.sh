#!/usr/bin/env bash
# A slow actor (alive and reporting, but each step takes 0.5 s: LAW_DELAY_AT
# seam) does not hang a sync iteration: when the learner pauses collection, the
# slow actor is still finishing its running episodes; the learner waits
# service.drain_seconds for it, names it in one line and trains without those
# episodes. They are stored when they arrive (after the iteration was trained,
# so the next one trains on them), and the run ends with every episode stored
# exactly once: at the end the learner waits (service.flush_seconds) until the
# slow actor has finished, sent and stopped. It is never taken for a silent one.
# The step delay keeps the slow actor's running episodes seconds beyond
# drain_seconds (an episode here is ~12 steps): at 0.25 s they sometimes ended
# just past it, so the warning came with nothing left to arrive late.
# Usage: service_slow_actor_test.sh BIN SRC
source "$(dirname "$0")/lib.sh"
make_dataset
D=67
CFG_ITERATIONS=3 CFG_UPDATE_SIZE=12 make_config "$DIR/cfg.yaml" "service: {resend_seconds: 2, drain_seconds: 2}"
start L "$BIN/law-learner" --config "$DIR/cfg.yaml" --run-dir "$DIR/run" --domain $D --run slow
start A0 "$BIN/law-actor" --config "$DIR/cfg.yaml" --run-dir "$DIR/run" --actor-id 0 --domain $D --run slow
start A1 env LAW_DELAY_AT=actor.step:500 "$BIN/law-actor" --config "$DIR/cfg.yaml" --run-dir "$DIR/run" \
  --actor-id 1 --domain $D --run slow
check "the learner trains without the slow actor's last episodes and names it" \
  "wait_for $DIR/L.log 'training without the last episodes of actor 1 ' 240"
wait_exit L 300; rc=$?
check "the run completes" "[ $rc -eq 0 ] && [ -e $DIR/run/checkpoints/ckpt-000003.law ]"
wait_exit A0 60; r0=$?; wait_exit A1 120; r1=$?
check "both actors flush and exit 0" "[ $r0 -eq 0 ] && [ $r1 -eq 0 ]"
check "the learner waits for the slow actor's last flush (no 'stopping before')" "! grep -q 'stopping before' $DIR/L.log"
check "the slow actor is never reported silent" "! grep -q 'actor 1 silent' $DIR/L.log"
check_exactly_once "$DIR/run" "$DIR/A0.log" "$DIR/A1.log"
# Late: actor 1's records stored after their iteration was trained (the next one trains on them).
"$BIN/law" store list --run-dir "$DIR/run" > "$DIR/list.txt"
read -r late first_trained < <(python3 - "$DIR/list.txt" "$DIR/run/train_log.jsonl" <<'PY'
import json, sys
rows = [l.split() for l in open(sys.argv[1]) if not l.startswith("#")]
trained = [json.loads(l)["trained_records"] for l in open(sys.argv[2])]  # store size when iteration i trained
late = sum(1 for r in rows if r[2] == "1" and int(r[0]) >= trained[int(r[1])])
print(late, trained[0])
PY
)
check "some of actor 1's episodes arrive after their iteration was trained ($late) and are stored" "[ ${late:-0} -gt 0 ]"
echo "figures: $late episode(s) of the slow actor stored after their iteration was trained (iteration 0 on $first_trained); stored $n of $sent, duplicates 0"
finish service_slow_actor_test
