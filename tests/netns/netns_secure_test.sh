#!/usr/bin/env bash
# deploy/launch.sh --secure across hosts that are network namespaces (a learner
# host L and two actor hosts A and B, joined by a bridge, reached through
# tests/netns/nsrsh.sh), with two more hosts on the same network:
#   X  has no certificate (a plain participant, deploy/cyclonedds/lan.xml);
#   Y  has an actor's certificate (actor-0's identity, the run's secure XML).
# While the run collects, each tries to publish what only the learner may:
# acks (one that says an actor's trajectories are all durable, which would make
# it drop what it has not delivered), weights and run control. DDS Security
# refuses every attempt, not the project's code: X's writers never match a
# reader (its handshake with the run fails; the same participant reaches a
# plain reader on the learner's host: the positive control), Y's are not even
# created (its permissions grant none of those topics). Y's own partition is open to it (the
# positive control: its trajectory writer matches the learner). The run
# finishes, every process under its own identity, every episode stored once.
# Secrets where they belong: the actor hosts run as another user (nobody), the
# identities are made in the launcher's directory (LAW_SECRETS_DIR), never in
# the run directory; each host holds only its own identity, 0700, which the
# actors' user cannot read for the CA's or the learner's key (and can for its
# own: the positive control), and the hosts' copies go when the run ends. Acks
# go in each actor's own partition: actor-0's identity may not read actor 1's
# (and reads its own: the positive control).
# Needs root and ip netns (else skipped, 77).
# Usage: netns_secure_test.sh BIN SRC
source "$2/tests/service/lib.sh"
source "$(dirname "$0")/netns_lib.sh"
netns_require
command -v openssl > /dev/null || { echo "SKIP: openssl missing"; exit 77; }
D=81
make_dataset
make_config "$DIR/cfg.yaml" "service: {resend_seconds: 2}"
netns_up L A B X Y || { echo "FAILED: could not set up the namespaces"; exit 1; }
# The hosts' shells: nsrsh.sh's, but the actor hosts run as nobody (HOME of its own).
NOBODY=(setpriv --reuid=65534 --regid=65534 --clear-groups)
mkdir -m 777 "$DIR/nobody"
chmod 755 "$DIR"
cat > "$DIR/rsh.sh" << EOF
#!/bin/sh
ns="\$1"
shift
case "\$ns" in
  $(ns_name A) | $(ns_name B)) exec ip netns exec "\$ns" ${NOBODY[*]} env HOME=$DIR/nobody sh -c "\$*" ;;
esac
exec ip netns exec "\$ns" sh -c "\$*"
EOF
chmod 755 "$DIR/rsh.sh"
export LAW_RSH="$DIR/rsh.sh" LAW_SECRETS_DIR="$DIR/secrets"
umask 000  # the run directory is written by both users
printf '%s %s\n%s %s\n%s %s\n' "$(ns_name L)" "$(ns_addr L)" "$(ns_name A)" "$(ns_addr A)" "$(ns_name B)" "$(ns_addr B)" \
  > "$DIR/hosts"
RUN="$DIR/sec"
start launch "$SRC/deploy/launch.sh" "$DIR/hosts" --config "$DIR/cfg.yaml" --domain $D --bin "$BIN" --run-dir "$RUN" \
  --secure --set dagger.iterations=5 --set dagger.update_size=120
check "the secure run starts: identities made, each host sent its own" \
  "wait_for $DIR/launch.log 'each host has its own' 60 && grep -q 'DDS Security' $DIR/launch.log"
check "the actors collect, under their own identities" "wait_for $RUN/logs/actor-1.log 'collecting from draw' 120"
for p in learner actor-0 actor-1; do
  check "$p runs under its own identity" "tr '\\0' '\\n' < /proc/\$(cat $RUN/pids/$p.pid)/environ | grep -qx 'LAW_DDS_IDENTITY=$p'"
done
RID=$(python3 -c "import json; print(json.load(open('$RUN/run.json'))['run_id'])")
RUNNAME=sec
# Where the identities are: made in the launcher's directory; each host's part
# in /tmp/law-secrets-<uid of its user>/<run>-<host>.
MADE=$(ls -d "$DIR"/secrets/sec-*/security)
SL=/tmp/law-secrets-0/sec-$(ns_name L)
SA=/tmp/law-secrets-65534/sec-$(ns_name A)
check "the actors run as another user (uid 65534)" \
  "grep -Eq '^Uid:[[:space:]]+65534' /proc/\$(cat $RUN/pids/actor-0.pid)/status && ! grep -Eq '^Uid:[[:space:]]+65534' /proc/\$(cat $RUN/pids/learner.pid)/status"
check "no private key is in the run directory (a shared file system shows it every host)" \
  "[ -z \"\$(find $RUN -name '*key*.pem')\" ] && [ -s $MADE/ca/identity_ca_key.pem ]"
check "actor host A holds its own identity only: no other actor's, no learner's, no CA key" \
  "[ -s $SA/actor-0/key.pem ] && [ ! -e $SA/actor-1 ] && [ ! -e $SA/learner ] && [ ! -e $SA/ca/identity_ca_key.pem ] && [ -s $SL/learner/key.pem ]"
check "the actors' user cannot read the CA's keys or the learner's key" \
  "! ${NOBODY[*]} cat $MADE/ca/identity_ca_key.pem $MADE/ca/permissions_ca_key.pem > /dev/null 2>&1 && ! ${NOBODY[*]} cat $SL/learner/key.pem > /dev/null 2>&1 && ! ${NOBODY[*]} ls $SL > /dev/null 2>&1"
check "positive control: the actors' user reads its own key" "${NOBODY[*]} cat $SA/actor-0/key.pem | grep -q 'PRIVATE KEY'"

# in_ns HOST CMD...: CMD in HOST's namespace with lan.xml's variables (discovery to the learner).
in_ns() {
  local h="$1"
  shift
  ip netns exec "$(ns_name "$h")" env LAW_DDS_ADDRESS="$(ns_addr "$h")" LAW_DDS_PEERS="$(ns_addr L)" "$@"
}
PLAIN=(CYCLONEDDS_URI="file://$SRC/deploy/cyclonedds/lan.xml")
ACTOR0=(CYCLONEDDS_URI="file://$SA/cyclonedds.xml" LAW_DDS_SECURITY_DIR="$SA" LAW_DDS_IDENTITY=actor-0)
in_ns Y env "${ACTOR0[@]}" "$BIN/law-wire-check" --domain $D --run $RUNNAME inject --kind garbage --actor-id 0 \
  --run-id "$RID" --seq 5000 > "$DIR/y-inject.log" 2>&1
check "positive control: Y's identity may publish in its own partition, and reaches the learner" \
  "grep -q injected $DIR/y-inject.log && wait_for $RUN/logs/learner.log 'refused a trajectory from actor 0 (malformed)' 20"
# Positive control for X: the same plain participant reaches a plain reader on
# the learner's host (another run name), so its "no reader matched" below is
# DDS Security's refusal, not a discovery that fails.
in_ns L env "${PLAIN[@]}" "$BIN/law-wire-check" --domain $D --run plain_ctl read-weights --timeout 30 \
  > "$DIR/l-plain.log" 2>&1 &
plain_reader=$!
in_ns X env "${PLAIN[@]}" "$BIN/law-wire-check" --domain $D --run plain_ctl forge --what weights --actor-id 0 \
  --run-id "$RID" --timeout 20 > "$DIR/x-plain.log" 2>&1
rc=$?
kill "$plain_reader" 2> /dev/null
wait "$plain_reader" 2> /dev/null
check "positive control: X's plain participant reaches a plain reader on the learner's host" "[ $rc -eq 0 ]"
live=1  # the learner ran through every attempt (a peer finds no reader of a run that has ended, too)
for what in acks weights control; do
  in_ns X env "${PLAIN[@]}" "$BIN/law-wire-check" --domain $D --run $RUNNAME forge --what $what --actor-id 0 \
    --run-id "$RID" --timeout 4 > "$DIR/x-$what.log" 2>&1
  rc=$?
  kill -0 "$(cat "$RUN/pids/learner.pid")" 2> /dev/null || live=0
  check "X (no certificate): its $what writer matches no reader of the run" \
    "[ $rc -eq 4 ] && grep -q 'no reader matched on law/$RUNNAME/$what' $DIR/x-$what.log"
  in_ns Y env "${ACTOR0[@]}" "$BIN/law-wire-check" --domain $D --run $RUNNAME forge --what $what --actor-id 1 \
    --run-id "$RID" --timeout 6 > "$DIR/y-$what.log" 2>&1
  rc=$?
  check "Y (actor-0's certificate): DDS Security refuses it a $what writer" \
    "[ $rc -eq 3 ] && grep -Eq 'create writer law/$RUNNAME/$what( \\[actor-1\\])?: Not Allowed By Security' $DIR/y-$what.log"
done
# Acks go in each actor's partition: actor-0's identity may read its own, not actor 1's.
in_ns Y env "${ACTOR0[@]}" "$BIN/law-wire-check" --domain $D --run $RUNNAME read-acks --actor-id 1 --timeout 3 \
  > "$DIR/y-acks-1.log" 2>&1
rc=$?
check "Y (actor-0's certificate): DDS Security refuses it a reader of actor 1's acks" \
  "[ $rc -eq 3 ] && grep -q 'create reader law/$RUNNAME/acks \\[actor-1\\].*Not Allowed By Security' $DIR/y-acks-1.log"
in_ns Y env "${ACTOR0[@]}" "$BIN/law-wire-check" --domain $D --run $RUNNAME read-acks --actor-id 0 --timeout 8 \
  > "$DIR/y-acks-0.log" 2>&1
rc=$?
check "positive control: Y reads actor 0's acks, and only actor 0's" \
  "[ $rc -eq 0 ] && grep -q '^ack for actor 0 ' $DIR/y-acks-0.log && ! grep -v '^ack for actor 0 ' $DIR/y-acks-0.log | grep -q '^ack for'"
check "the attempts ran while the learner was up" "[ $live -eq 1 ]"
wait_exit launch 300
rc=$?
check "the secure run completes its 5 iterations" "[ $rc -eq 0 ] && [ -e $RUN/checkpoints/ckpt-000005.law ]"
check "the hosts' copies of the identities are gone with the run" "[ ! -e $SA ] && [ ! -e $SL ]"
check "no actor applied the forged weights version 999" "! grep -q 'weights version 999' $RUN/logs/actor-0.log $RUN/logs/actor-1.log"
stats=$(cat "$RUN/store-stats.json" 2> /dev/null)
n=$(echo "$stats" | json_get "['trajectories']" 2> /dev/null)
sent=$(flushed_episodes "$RUN"/logs/actor-0.log "$RUN"/logs/actor-1.log)
check "every episode the actors finished ($sent) is stored once (${n:-?})" \
  "[ -n '$n' ] && [ $sent -gt 0 ] && [ $sent -eq $n ] && [ \"\$(echo '$stats' | json_get \"['duplicates']\")\" = 0 ]"
finish netns_secure_test
