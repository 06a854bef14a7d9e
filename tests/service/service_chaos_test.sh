#!/usr/bin/env bash
# Chaos over one run (reproducible: bash's RANDOM is seeded): 3 actors, one of
# them SIGKILLed at random every 2-4 s and restarted; meanwhile the learner is
# SIGKILLed four times at random moments through the fault-injection seam
# (mid-ingest, right after a checkpoint, mid-training, mid-checkpoint-write)
# and twice more right after a checkpoint, resumed each time; before the last
# two resumes the newest checkpoint is damaged (a flipped byte, then a torn
# file), which the resume must detect, report in one line, and pass over for
# the previous one. In the end: the run
# completes, nothing is stored twice, and no draw is lost (every draw below
# where each actor's last process stopped is stored: what a killed actor held
# unacked was collected again by a restart).
# Each actor holds at most ~10 unacked trajectories (outbox_bytes), so a learner
# that is down for long under load does not make the actors pile up hundreds
# of episodes that the next iteration then trains on (or that a kill loses).
# Usage: service_chaos_test.sh BIN SRC
source "$(dirname "$0")/lib.sh"
make_dataset
D=65
CFG_ITERATIONS=4 CFG_UPDATE_SIZE=10 make_config "$DIR/cfg.yaml" "service: {resend_seconds: 2, outbox_bytes: 400000}" \
  "checkpoints: {keep: 5}"
RANDOM=20261214
RUN="$DIR/run"
points=(ingest.appended checkpoint.saved trainer.step checkpoint.writing)
plans=()
for p in "${points[@]}"; do
  case $p in
    ingest.appended) plans+=("$p:$((3 + RANDOM % 12))") ;;
    trainer.step) plans+=("$p:$((2 + RANDOM % 15))") ;;
    *) plans+=("$p:1") ;;  # the next checkpoint this learner writes
  esac
done
# Two more kills right after checkpoints, each followed by damage to the newest one.
plans+=(checkpoint.saved:2 checkpoint.saved:1)
echo "learner crash plans: ${plans[*]}"

gen=0
learner() {  # learner [--resume] [crash plan]
  gen=$((gen + 1))
  L=L$gen
  if [ -n "${2:-}" ]; then
    LAW_CRASH_AT=$2 start $L "$BIN/law-learner" --config "$DIR/cfg.yaml" --run-dir "$RUN" --domain $D --run chaos $1
  else
    start $L "$BIN/law-learner" --config "$DIR/cfg.yaml" --run-dir "$RUN" --domain $D --run chaos $1
  fi
}
declare -a CUR
actor() {  # actor ID GENERATION
  CUR[$1]=A$1_$2
  start "${CUR[$1]}" "$BIN/law-actor" --config "$DIR/cfg.yaml" --run-dir "$RUN" --actor-id $1 --domain $D --run chaos
}
newest_ckpt() { ls "$RUN"/checkpoints/ckpt-*.law 2>/dev/null | sort | tail -n 1; }

learner "" "${plans[0]}"
for a in 0 1 2; do actor $a 0; done
t_start=$(date +%s)
learner_kills=0 actor_kills=0 damaged=() resumed_ok=0 unexpected=""
next_kill=$((t_start + 4))
last_iteration=0
while true; do
  now=$(date +%s)
  [ $((now - t_start)) -gt 480 ] && { unexpected="no end within 480 s"; break; }
  if ! kill -0 "${PIDS[$L]}" 2>/dev/null; then
    wait "${PIDS[$L]}"; rc=$?
    unset "PIDS[$L]"
    [ $rc -eq 0 ] && break
    [ $rc -ne 137 ] && { unexpected="$L exited $rc"; break; }
    learner_kills=$((learner_kills + 1))
    # Damage the newest checkpoint before two of the resumes (when there is an older one to fall back to).
    n_ckpt=$(ls "$RUN"/checkpoints/ckpt-*.law 2>/dev/null | wc -l)
    if [ $learner_kills -ge 5 ] && [ "$n_ckpt" -ge 2 ]; then
      f=$(newest_ckpt)
      size=$(stat -c %s "$f")
      if [ ${#damaged[@]} -eq 0 ]; then
        printf '\xff' | dd of="$f" bs=1 seek=$((size / 2)) conv=notrunc 2> /dev/null  # a flipped byte
      else
        truncate -s $((size / 2)) "$f"  # a torn file
      fi
      damaged+=("$(basename "$f")")
    fi
    echo "learner kill $learner_kills: $n_ckpt checkpoints, damaged so far: ${damaged[*]:-none}"
    plan=""
    [ $learner_kills -lt ${#plans[@]} ] && plan=${plans[$learner_kills]}
    learner --resume "$plan"
  fi
  it=$(sed -n 's/.*iteration \([0-9]*\): collecting.*/\1/p' "$DIR/$L.log" 2>/dev/null | tail -n 1)
  [ -n "$it" ] && last_iteration=$it
  # Actor kills until the last iteration starts (a kill then could end the run with a gap to refill).
  if [ "$now" -ge $next_kill ] && [ "$last_iteration" -lt 3 ]; then
    a=$((RANDOM % 3))
    kill -9 "${PIDS[${CUR[$a]}]}" 2>/dev/null
    wait "${PIDS[${CUR[$a]}]}" 2>/dev/null
    unset "PIDS[${CUR[$a]}]"
    actor_kills=$((actor_kills + 1))
    actor $a $actor_kills
    next_kill=$((now + 2 + RANDOM % 3))
  fi
  sleep 0.5
done
wall=$(($(date +%s) - t_start))
check "the run completes (${unexpected:-ok})" "[ -z '$unexpected' ] && [ -e $RUN/checkpoints/ckpt-000004.law ]"
check "the learner was killed at all ${#plans[@]} planned points ($learner_kills)" "[ $learner_kills -eq ${#plans[@]} ]"
resumes=$(cat "$DIR"/L*.log | grep -c 'resuming run\|no checkpoint in')
check "every resume succeeded ($resumes of $learner_kills)" "[ $resumes -eq $learner_kills ]"
check "two checkpoints were damaged (${damaged[*]})" "[ ${#damaged[@]} -eq 2 ]"
for f in "${damaged[@]}"; do
  check "$f was reported in one line by the resume after it, which used the previous one" \
    "grep -h -A1 'skipping damaged checkpoint.*$f' $DIR/L*.log | grep -q 'resuming run'"
done
check "no other checkpoint was reported damaged" \
  "! grep -h 'skipping damaged checkpoint' $DIR/L*.log | grep -v -e '${damaged[0]:-none}' -e '${damaged[1]:-none}' | grep -q ."
for a in 0 1 2; do wait_exit "${CUR[$a]}" 60 > /dev/null; done
check "actors were killed ($actor_kills times) and restarted" "[ $actor_kills -ge 5 ]"
stats=$(stat_json "$RUN")
check "nothing stored twice" "[ \"\$(echo '$stats' | json_get \"['duplicates']\")\" = 0 ]"
# Each actor's last process began at the learner's watermark and collected in
# order, so every draw below where it stopped must be stored: what the killed
# processes held unacked was collected again, and nothing acked was lost.
# Draws above that point are not lost, only not reached before the run ended
# (a killed process may have stored some of them out of order).
for a in 0 1 2; do
  below=$(sed -n 's/.*every draw below \([0-9]*\) is stored.*/\1/p' "$DIR/${CUR[$a]}.log" | tail -n 1)
  echo "${below:--1}"
done > "$DIR/frontier"
gaps=$("$BIN/law" store list --run-dir "$RUN" | python3 -c "
import sys, collections
frontier = [int(x) for x in open('$DIR/frontier')]
seqs = collections.defaultdict(set)
for line in sys.stdin:
    if line.startswith('#'): continue
    f = line.split()
    seqs[int(f[2])].add(int(f[4]))
lost = sum(1 for a in range(3) for s in range(max(frontier[a], 0)) if s not in seqs[a])
unreached = sum(max(s) + 1 - len(s) for s in seqs.values()) - lost
print(lost, min(frontier), unreached, len(seqs), sum(len(s) for s in seqs.values()))")
read -r lost min_frontier unreached n_actors n_stored <<< "$gaps"
check "no draw lost: every draw below where each actor's last process stopped is stored ($lost missing)" \
  "[ $lost -eq 0 ] && [ $min_frontier -ge 0 ] && [ $n_actors -eq 3 ]"
check "the train log has iterations 0..3 (a line lost to a kill after a checkpoint is restored from it)" \
  "python3 -c 'import json; it=[json.loads(l)[\"iteration\"] for l in open(\"$RUN/train_log.jsonl\")]; assert sorted(set(it))==[0,1,2,3], it'"
echo "figures: wall ${wall} s; learner killed $learner_kills times (${plans[*]}), resumed $resumes times, damaged checkpoints passed over ${#damaged[@]}; actors killed $actor_kills times; stored $n_stored, duplicates 0, draws lost $lost, not reached before the end $unreached"
finish service_chaos_test
