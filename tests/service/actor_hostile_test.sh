#!/usr/bin/env bash
# A stranger on the learner's topics (tests/wire/hostile_learner.c: the IDL
# alone, no project code) joins a plain loopback run of a learner and two
# actors in iteration 1 and sends each kind of sample an actor must refuse: a
# stop from another run; this run's control with supervision "nope" and with
# "law-2147483647"; NaN weights and weights of another architecture (each
# announced by a control of this run); weights 3x the size; the current blob
# replayed as the next version; for each actor, an ack beyond what it sent and
# one with 10^7 seqs above its watermark; an ack encoded XCDR2 big-endian (the
# bytes over which Cyclone 0.10.2's deserialiser reads past its buffer:
# tests/fuzz/corpus/ack/regress-xcdr2-be-overread). Every actor refuses each, counted by
# kind in its metrics line, keeps collecting, and the run finishes with exit 0,
# every actor's seqs stored 0..n-1 without a gap, exactly once.
# Usage: actor_hostile_test.sh BIN SRC
source "$(dirname "$0")/lib.sh"
make_dataset
D=83
RUN=actor_hostile_$$
CFG_ITERATIONS=3 CFG_UPDATE_SIZE=40 make_config "$DIR/cfg.yaml" "service: {resend_seconds: 2}"
"$BIN/law-test-bad-weights" "$DIR/cfg.yaml" "$DIR/nan.law" "$DIR/arch.law"
check "the bad weights are written" "[ -s $DIR/nan.law ] && [ -s $DIR/arch.law ]"
start L "$BIN/law-learner" --config "$DIR/cfg.yaml" --run-dir "$DIR/run" --domain $D --run $RUN
# Slow actors (150 ms a step), so that iteration 1 outlasts the stranger's
# controls: a control of this run is taken, and one that says "collect" while
# the learner waits for the actors to pause would keep them collecting (plain
# mode cannot tell it from the learner's; docs/RELIABILITY.md).
for a in 0 1; do
  LAW_DELAY_AT=actor.step:150 start A$a "$BIN/law-actor" --config "$DIR/cfg.yaml" --run-dir "$DIR/run" --actor-id $a \
    --domain $D --run $RUN
done
check "the actors collect" "wait_for $DIR/A1.log 'collecting from draw' 60"
"$BIN/law-hostile-learner" $D $RUN 2 "$DIR/nan.law" "$DIR/arch.law" \
  "$SRC/tests/fuzz/corpus/ack/regress-xcdr2-be-overread" > "$DIR/stranger.log" 2>&1
rc=$?
check "the stranger sent its 15 samples" "[ $rc -eq 0 ] && [ \$(grep -c '^sent ' $DIR/stranger.log) -eq 15 ]"
wait_exit L 300
rc=$?
check "the learner finishes the schedule and exits 0" "[ $rc -eq 0 ] && [ -e $DIR/run/checkpoints/ckpt-000003.law ]"
for a in 0 1; do
  wait_exit A$a 90
  rc=$?
  check "actor $a exits 0 after the learner's stop" "[ $rc -eq 0 ] && grep -q 'every trajectory is durable' $DIR/A$a.log"
done
# What each actor counted, by kind (its last metrics line).
for a in 0 1; do
  refused_kinds "$DIR/run/metrics/actor-$a.jsonl" "$DIR/kinds-$a.txt"
  kind() { refused_kind "$DIR/kinds-$a.txt" "$1"; }
  # run: the other run's stop; supervision: nope, law-2147483647; weights: NaN,
  # another architecture; oversized: 3x; version: the replay (refused when the
  # learner announces the real next version); ack: both of this actor's;
  # malformed: the XCDR2 big-endian ack, refused before Cyclone deserialises it.
  for k in "run 1" "supervision 2" "weights 2" "oversized 1" "version 1" "ack 2" "malformed 1"; do
    set -- $k
    check "actor $a refused $1: $2 (counted $(kind $1))" "[ \"$(kind $1)\" = $2 ]"
  done
  check "actor $a: 10 refusals in all" "[ \"$(kind total)\" = 10 ]"
  check "actor $a: each kind logged once (the first), naming the value" \
    "[ \$(grep -c 'from the learner.s topics (supervision)' $DIR/A$a.log) -eq 1 ] && grep -q \"unknown oracle 'nope' (goal, law-pano, law-step or law-N with 1 <= N <= 1000)\" $DIR/A$a.log && grep -q 'weights 1: policy: parameter .* not finite' $DIR/A$a.log && grep -q 'watermark 1099511627776, the actor has sent only seqs below' $DIR/A$a.log"
  check "actor $a collected on after the other run's stop (weights 2 or later at the end)" \
    "python3 -c 'import json; l=[json.loads(x) for x in open(\"$DIR/run/metrics/actor-$a.jsonl\")]; assert l[-1][\"policy_version\"] >= 2'"
done
check "the learner saw the actors' refusals (its metrics' actors.refused)" \
  "python3 -c 'import json; l=[json.loads(x) for x in open(\"$DIR/run/metrics/learner.jsonl\")]; assert max(x[\"actors\"].get(\"0\", {}).get(\"refused\", 0) for x in l) >= 1'"
check_exactly_once "$DIR/run" "$DIR/A0.log" "$DIR/A1.log"
"$BIN/law" store list --run-dir "$DIR/run" > "$DIR/list.txt"
for a in 0 1; do
  check "actor $a's seqs are stored 0..n-1 without a gap" \
    "seqs_gapless $DIR/list.txt $a"
done
finish actor_hostile_test
