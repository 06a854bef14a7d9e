#!/usr/bin/env bash
# Secure runs never mix. Three secure runs at once, each a learner and one actor
# completing an iteration:
#   A: domain 71, run name N, identities of CA a;
#   B: domain 71 (the same), another run name, identities of CA b;
#   C: domain 72, the same run name N and the same identities as A.
# Each store holds only its own actor's records under its own run id, each
# actor applied only its own learner's weights (the three differ: other
# seeds), each learner saw only its own actor; and A's identities may not even
# open run B's topics (the grants name the run).
# Usage: secure_isolation_test.sh BIN SRC
source "$(dirname "$0")/../service/lib.sh"
source "$(dirname "$0")/lib.sh"
N=sec_iso_$$
declare -A DOM=([A]=71 [B]=71 [C]=72) NAME=([A]=$N [B]=sec_iso_other_$$ [C]=$N) SEED=([A]=3 [B]=5 [C]=7) ACTOR=([A]=0 [B]=1 [C]=2)
make_dataset
identities "$DIR/A" --run "$N" --actors 3
identities "$DIR/B" --run "${NAME[B]}" --actors 3
declare -A SEC=([A]=$DIR/A/security [B]=$DIR/B/security [C]=$DIR/A/security)
for r in A B C; do
  make_config "$DIR/$r.yaml"
  sed -i "s/^seed: 3$/seed: ${SEED[$r]}/" "$DIR/$r.yaml"
  common=(--config "$DIR/$r.yaml" --run-dir "$DIR/$r" --domain "${DOM[$r]}" --run "${NAME[$r]}" --set dagger.iterations=1
    --set dagger.epochs=1)
  start learner$r $(as "${SEC[$r]}" learner) "$BIN/law-learner" "${common[@]}"
  a=${ACTOR[$r]}
  start actor$r $(as "${SEC[$r]}" actor-$a) "$BIN/law-actor" "${common[@]}" --actor-id "$a"
done
check "run A's identities may not open run B's topics" \
  "! $(as "$DIR/A/security" actor-0) $WIRE --domain 71 --run ${NAME[B]} read-weights --timeout 5 > $DIR/cross.log 2>&1 &&
   grep -q 'create topic law/${NAME[B]}/weights: Not Allowed By Security' $DIR/cross.log"
for r in A B C; do
  wait_exit learner$r 150; rc=$?
  check "run $r: the learner completes its iteration" "[ $rc -eq 0 ] && [ -e $DIR/$r/checkpoints/ckpt-000001.law ]"
  wait_exit actor$r 60; rc=$?
  check "run $r: its actor flushes and exits 0" "[ $rc -eq 0 ] && grep -q 'every trajectory is durable' $DIR/actor$r.log"
done
for r in A B C; do
  a=${ACTOR[$r]}
  sed -n 's/.*published weights version \([0-9]*\) .*crc \([0-9a-f]*\)).*/\1 \2/p' "$DIR/learner$r.log" | sort -u > "$DIR/pub$r.txt"
  sed -n 's/.*applied weights version \([0-9]*\) (crc \([0-9a-f]*\)).*/\1 \2/p' "$DIR/actor$r.log" | sort -u > "$DIR/applied$r.txt"
done
check "the three learners published different weights (other seeds)" \
  "[ \$(cat $DIR/pubA.txt $DIR/pubB.txt $DIR/pubC.txt | sort -u | wc -l) -eq \$(cat $DIR/pubA.txt $DIR/pubB.txt $DIR/pubC.txt | wc -l) ]"
for r in A B C; do
  a=${ACTOR[$r]}
  stats=$(stat_json "$DIR/$r")
  sent=$(flushed_episodes "$DIR/actor$r.log")
  rid=$(run_id "$DIR/$r")
  check "run $r: its store holds its actor's $sent episodes and nothing else" \
    "[ $sent -ge 8 ] && [ \"\$(echo '$stats' | json_get \"['per_actor']\")\" = \"{'$a': $sent}\" ]"
  check "run $r: every stored record carries its run id" \
    "$BIN/law store list --run-dir $DIR/$r > $DIR/list$r.txt && [ \$(grep -vc '^#' $DIR/list$r.txt) -eq $sent ] &&
     [ -z \"\$(awk '!/^#/ && \$4 != \"$rid\"' $DIR/list$r.txt)\" ]"
  check "run $r: its actor applied its own learner's weights only" \
    "[ -s $DIR/applied$r.txt ] && [ -z \"\$(comm -13 $DIR/pub$r.txt $DIR/applied$r.txt)\" ]"
  check "run $r: its learner saw only its actor" \
    "grep -q 'actor $a joined' $DIR/learner$r.log && ! grep -v 'actor $a joined' $DIR/learner$r.log | grep -qE 'actor [0-9]+ joined'"
done
finish secure_isolation_test
