#!/usr/bin/env bash
# DDS Security on the service (deploy/security/make-identities.sh):
#  1. the identities and documents: certificates verify against the identity
#     CA, governance and permissions are S/MIME-signed by the permissions CA,
#     a second run of the script keeps the keys;
#  2. while a secure learner waits for its actors, a probe with a valid actor
#     identity receives its weights, `law top` with the monitor identity shows
#     the learner (and that identity may not read weights), and attackers try
#     their luck:
#     - participants without security (the plain loopback XML) read none of
#       the learner's weights (only each other's) and find no trajectory reader
#       to inject into;
#     - identities of another CA with the real learner's and actor's names
#       (subjects), grants and run name fail the handshake: they can neither
#       inject trajectories nor publish weights;
#     - a valid actor identity may not create a weights writer (local access
#       control), and with access control turned off in its own copy of the
#       governance its weights still match no reader;
#     - a valid actor identity injecting a malformed trajectory does reach the
#       learner (refused by its validation): the positive control;
#     - actor 0's identity may not publish in actor 1's partition (local access
#       control), and claiming actor 1 in its own partition is refused by the
#       learner (identity);
#  3. then two secure actors complete the iteration: every episode stored once,
#     only the real actors' records in the store, the learner refused only the
#     positive control and the misattributed sample, the actors and the probe
#     saw none of the forged weights.
# Usage: secure_service_test.sh BIN SRC
source "$(dirname "$0")/../service/lib.sh"
source "$(dirname "$0")/lib.sh"
D=70
RUN=sec_svc_$$
R="$DIR/run"
make_dataset
make_config "$DIR/cfg.yaml"
SETS=(--set dagger.iterations=1 --set dagger.epochs=1)

# --- 1. identities
identities "$R" --run "$RUN" --actors 2
S="$R/security"
check "make-identities wrote the XML, the CAs and an identity per role" \
  "[ -s $S/cyclonedds.xml ] && for i in learner monitor actor-0 actor-1; do [ -s $S/\$i/cert.pem ] && [ -s $S/\$i/key.pem ] && [ -s $S/\$i/permissions.p7s ] || exit 1; done"
check "every certificate verifies against the identity CA" \
  "openssl verify -CAfile $S/ca/identity_ca.pem $S/*/cert.pem > /dev/null"
check "governance and permissions are S/MIME-signed by the permissions CA" \
  "for f in $S/governance.p7s $S/*/permissions.p7s; do openssl smime -verify -in \$f -CAfile $S/ca/permissions_ca.pem -out /dev/null 2> /dev/null || exit 1; done"
check "a document signed by another key does not verify" \
  "openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -subj /CN=x -keyout $DIR/x.key -out $DIR/x.pem 2> /dev/null &&
   openssl smime -sign -text -in $S/governance.xml -signer $DIR/x.pem -inkey $DIR/x.key -out $DIR/x.p7s &&
   ! openssl smime -verify -in $DIR/x.p7s -CAfile $S/ca/permissions_ca.pem -out /dev/null 2> /dev/null"
check "the learner's grant publishes weights; an actor's does not, and names this run's topics" \
  "grep -q '<topic>law/$RUN/weights</topic>' $S/learner/permissions.xml &&
   ! sed -n '/<publish>/,/<\/publish>/p' $S/actor-0/permissions.xml | grep -q weights &&
   sed -n '/<publish>/,/<\/publish>/p' $S/actor-0/permissions.xml | grep -q 'law/$RUN/trajectories'"
sum_before=$(cat "$S"/*/key.pem "$S"/ca/*.pem | sha256sum)
identities "$R" --run "$RUN" --actors 2
check "running make-identities again keeps the keys and certificates" "[ \"\$(cat $S/*/key.pem $S/ca/*.pem | sha256sum)\" = '$sum_before' ]"

# --- 2. a secure learner, then the attacks while it waits for its actors
start learner $(as "$S" learner) "$BIN/law-learner" --config "$DIR/cfg.yaml" --run-dir "$R" --domain $D --run "$RUN" "${SETS[@]}"
check "the secure learner publishes weights version 0" "wait_for $DIR/learner.log 'published weights version 0' 60"
RID=$(run_id "$R")
# The probe: a valid actor identity that prints every weights version it receives.
start probe $(as "$S" actor-1) "$WIRE" --domain $D --run "$RUN" read-weights --count 100 --timeout 40
check "a valid actor identity receives the learner's weights" "wait_for $DIR/probe.log 'received version 0 .* verified' 20"

$(as "$S" monitor) "$BIN/law" top --run "$RUN" --domain $D --once --wait 4 > "$DIR/top.log" 2>&1
check "law top with the monitor identity shows the secure learner" "grep -q '^learner: iteration' $DIR/top.log"
$(as "$S" monitor) "$WIRE" --domain $D --run "$RUN" read-weights --timeout 2 > "$DIR/monitor-weights.log" 2>&1
check "the monitor identity may not read the weights" "grep -q 'law/$RUN/weights: Not Allowed By Security' $DIR/monitor-weights.log"

# Attackers: another CA's "learner" (same subject, same grants, same run name).
identities "$DIR/forged/run" --run "$RUN" --actors 1
F="$DIR/forged/run/security"
check "the forged learner has the real learner's subject" \
  "[ \"\$(openssl x509 -noout -subject -in $F/learner/cert.pem)\" = \"\$(openssl x509 -noout -subject -in $S/learner/cert.pem)\" ]"
# A valid actor whose own governance copy turns write access control off (as
# a patched library would skip its local check); signed with the permissions
# CA only so that its own participant starts.
T="$DIR/tampered"
mkdir -p "$T" && cp -r "$S/." "$T/"
sed -i 's|<enable_write_access_control>true|<enable_write_access_control>false|' "$T/governance.xml"
openssl smime -sign -text -in "$T/governance.xml" -out "$T/governance.p7s" -signer "$S/ca/permissions_ca.pem" \
  -inkey "$S/ca/permissions_ca_key.pem"
sed "s|file:[^<]*/governance.p7s|file:$T/governance.p7s|" "$S/cyclonedds.xml" > "$T/cyclonedds.xml"

start plain-read $(plain) "$WIRE" --domain $D --run "$RUN" read-weights --count 100 --timeout 8
start plain-inject $(plain) "$WIRE" --domain $D --run "$RUN" inject --kind garbage --actor-id 900 --run-id "$RID"
start plain-weights $(plain) "$WIRE" --domain $D --run "$RUN" publish-weights --version 999 --run-id "$RID" --bytes 4096 --hold 60
start forged-inject $(as "$F" actor-0) "$WIRE" --domain $D --run "$RUN" inject --kind garbage --actor-id 901 \
  --partition actor-0 --run-id "$RID"
start forged-weights $(as "$F" learner) "$WIRE" --domain $D --run "$RUN" publish-weights --version 998 --run-id "$RID" --bytes 4096 --hold 60
start tampered-weights $(as "$T" actor-0) "$WIRE" --domain $D --run "$RUN" publish-weights --version 997 --run-id "$RID" --bytes 4096 --hold 60
$(as "$S" actor-0) "$WIRE" --domain $D --run "$RUN" publish-weights --version 996 --run-id "$RID" --hold 0 > "$DIR/actor-weights.log" 2>&1
rc=$?
check "a valid actor identity may not create a weights writer" "[ $rc -ne 0 ] && grep -q 'create writer law/$RUN/weights: Not Allowed By Security' $DIR/actor-weights.log"
$(as "$S" actor-0) "$WIRE" --domain $D --run "$RUN" inject --kind garbage --actor-id 0 --run-id "$RID" > "$DIR/control-inject.log" 2>&1
rc=$?
check "positive control: a valid actor identity's trajectory reaches the learner (and is refused as malformed)" \
  "[ $rc -eq 0 ] && wait_for $DIR/learner.log 'refused a trajectory from actor 0 (malformed)' 10"
# Actor 0's identity speaking for actor 1: its grant has only the partition actor-0.
$(as "$S" actor-0) "$WIRE" --domain $D --run "$RUN" inject --kind garbage --actor-id 1 --run-id "$RID" > "$DIR/as-1.log" 2>&1
rc=$?
check "a valid actor identity may not publish in another actor's partition" \
  "[ $rc -ne 0 ] && grep -q 'create writer law/$RUN/trajectories \[actor-1\]: Not Allowed By Security' $DIR/as-1.log"
$(as "$S" actor-0) "$WIRE" --domain $D --run "$RUN" inject --kind garbage --actor-id 1 --partition actor-0 --run-id "$RID" \
  > "$DIR/claims-1.log" 2>&1
rc=$?
check "a valid actor identity claiming another actor id in its own partition is refused (identity)" \
  "[ $rc -eq 0 ] && wait_for $DIR/learner.log \"refused a trajectory from actor 1 (identity): the sample says actor 1, its writer publishes in partition 'actor-0'\" 10"
wait_exit plain-read 30; rc=$?
check "a participant without security reads none of the learner's weights (only its fellow attacker's)" \
  "[ $rc -ne 0 ] && grep -q 'received version 999 ' $DIR/plain-read.log && ! grep -qv 'received version 999 \|^error:' $DIR/plain-read.log"
wait_exit plain-inject 30; rc=$?
check "a participant without security finds no trajectory reader" "[ $rc -ne 0 ] && grep -q 'no reader on law/$RUN/trajectories' $DIR/plain-inject.log"
wait_exit forged-inject 30; rc=$?
check "an identity of another CA finds no trajectory reader" "[ $rc -ne 0 ] && grep -q 'no reader on law/$RUN/trajectories' $DIR/forged-inject.log"
# Whichever side validates the other's certificate logs the failure.
check "the forged identities' handshakes with the run fail" "grep -q 'handshake.*failed: Certificate not valid' $DIR/learner.log $DIR/forged-*.log"

# --- 3. the actors complete the iteration (the forged weights writers still up)
for a in 0 1; do
  start actor$a $(as "$S" actor-$a) "$BIN/law-actor" --config "$DIR/cfg.yaml" --run-dir "$R" --actor-id $a --domain $D \
    --run "$RUN" "${SETS[@]}"
done
wait_exit learner 120; rc=$?
check "the secure run completes its iteration and the learner exits 0" "[ $rc -eq 0 ] && [ -e $R/checkpoints/ckpt-000001.law ]"
for a in 0 1; do
  wait_exit actor$a 60; rc=$?
  check "secure actor $a flushes and exits 0" "[ $rc -eq 0 ] && grep -q 'every trajectory is durable' $DIR/actor$a.log"
done
wait_exit probe 60
for p in plain-weights forged-weights tampered-weights; do kill -9 "${PIDS[$p]}" 2> /dev/null; wait_exit $p 5; done
stats=$(stat_json "$R")
n=$(echo "$stats" | json_get "['trajectories']")
sent=$(flushed_episodes "$DIR/actor0.log" "$DIR/actor1.log")
check "every episode the secure actors finished ($sent) is stored once ($n)" \
  "[ $n -ge 8 ] && [ $sent -eq $n ] && [ \"\$(echo '$stats' | json_get \"['duplicates']\")\" = 0 ]"
check "the store holds only actors 0 and 1" "[ \"\$(echo '$stats' | json_get \"['per_actor'].keys()\" )\" = \"dict_keys(['0', '1'])\" ]"
check "the learner never saw the attackers' trajectories (actors 900, 901)" "! grep -qE 'actor (900|901)' $DIR/learner.log"
check "the learner refused exactly two trajectories (the positive control, actor 0 claiming actor 1)" \
  "python3 -c 'import json; l=[json.loads(x) for x in open(\"$R/metrics/learner.jsonl\")]; assert l[-1][\"refused\"]==2, l[-1][\"refused\"]'"
check "the probe received versions 0 and 1 and none of the forged ones (996-999)" \
  "grep -q 'received version 1 ' $DIR/probe.log && ! grep -qE 'received version 99[6-9]' $DIR/probe.log"
check "no actor applied forged weights" "grep -q 'applied weights version 0 ' $DIR/actor0.log $DIR/actor1.log && ! grep -qE 'weights version 99[6-9]' $DIR/actor0.log $DIR/actor1.log"
sed -n 's/.*published weights version \([0-9]*\) .*crc \([0-9a-f]*\)).*/\1 \2/p' "$DIR/learner.log" | sort -u > "$DIR/pub.txt"
sed -n 's/.*applied weights version \([0-9]*\) (crc \([0-9a-f]*\)).*/\1 \2/p' "$DIR"/actor?.log | sort -u > "$DIR/applied.txt"
check "the actors applied only weights the learner published" "[ -s $DIR/applied.txt ] && [ -z \"\$(comm -13 $DIR/pub.txt $DIR/applied.txt)\" ]"
check "the tampered-governance weights writer matched no secure reader" "grep -q 'security_attributes mismatch' $DIR/tampered-weights.log"
finish secure_service_test
