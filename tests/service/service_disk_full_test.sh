#!/usr/bin/env bash
# The learner's disk is full (its run directory on a small tmpfs that a filler
# file fills before the first episode arrives): ingest stops acking and says
# why, the actors hold their trajectories, nothing is stored meanwhile; once
# the filler is removed the run goes on and completes, every episode stored
# exactly once, the store intact. Needs root (mount); skipped otherwise.
# Usage: service_disk_full_test.sh BIN SRC
source "$(dirname "$0")/lib.sh"
if [ "$(id -u)" -ne 0 ] || ! mkdir -p "$DIR/mnt" || ! mount -t tmpfs -o size=128m law-disk-full "$DIR/mnt" 2>/dev/null; then
  echo "SKIPPED: needs root to mount a small tmpfs (the learner's disk that fills up)"
  exit 77
fi
trap 'umount -l "$DIR/mnt" 2>/dev/null; cleanup' EXIT
make_dataset
D=63
# Each actor may hold 2 MB unacked (then it stops collecting): the backlog fits the disk once it is freed.
make_config "$DIR/cfg.yaml" "service: {resend_seconds: 2, outbox_bytes: 2000000}"
RUN="$DIR/mnt/full"
start L "$BIN/law-learner" --config "$DIR/cfg.yaml" --run-dir "$RUN" --domain $D --run full
check "the learner is up" "wait_for $DIR/L.log 'published weights version 0' 120"
# Fill the disk before the first episode arrives: every append fails with ENOSPC.
dd if=/dev/zero of="$DIR/mnt/filler" bs=64k > /dev/null 2>&1
for a in 0 1; do
  start A$a "$BIN/law-actor" --config "$DIR/cfg.yaml" --run-dir "$DIR/actors" --actor-id $a --domain $D --run full
done
stored() { stat_json "$RUN" | json_get "['trajectories']"; }
check "the learner says why it does not ack" "wait_for $DIR/L.log 'the store refuses appends: .*No space left on device' 120"
sleep 6
n1=$(stored)
read -r held held_mb < <(python3 -c "
import json
last = [json.loads(open('$DIR/actors/metrics/actor-%d.jsonl' % a).readlines()[-1]) for a in (0, 1)]
print(sum(x['outbox'] for x in last), max(x['outbox_bytes'] for x in last) / 1e6)")
check "nothing is stored while the disk is full ($n1)" "[ $n1 -eq 0 ]"
check "the actors hold their unacked trajectories ($held)" "[ $held -gt 0 ]"
check "within their bound (largest outbox $held_mb MB, bound 2 MB + one record)" \
  "python3 -c 'assert $held_mb < 2.0 + 0.6'"
check "the learner is still running" "kill -0 ${PIDS[L]}"

# Space returns: the run goes on to the end.
rm -f "$DIR/mnt/filler"
check "the learner notices the store takes appends again" "wait_for $DIR/L.log 'the store takes appends again' 60"
wait_exit L 240; rc=$?
check "the run completes both iterations" "[ $rc -eq 0 ] && [ -e $RUN/checkpoints/ckpt-000002.law ]"
wait_exit A0 60; r0=$?; wait_exit A1 60; r1=$?
check "both actors flush and exit 0" "[ $r0 -eq 0 ] && [ $r1 -eq 0 ]"
check_exactly_once "$RUN" "$DIR/A0.log" "$DIR/A1.log"
check "the store is intact (no damage, no torn tail)" \
  "[ \"\$(echo '$stats' | json_get \"['damaged_records'] + d['torn_tail_bytes']\")\" = 0 ]"
echo "figures: held by the actors during the outage $held trajectories (largest outbox $held_mb MB), stored meanwhile $n1, in the end $n, lost $((sent - n)), duplicates 0"
finish service_disk_full_test
