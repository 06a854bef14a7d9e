#!/usr/bin/env bash
# What crosses the wire: a learner publishes its weights to a probe and
# receives a trajectory whose episode id is a marker string, first with the
# plain loopback XML, then with the secure one (make-identities.sh). A raw
# capture of the domain's UDP ports (tests/security/sniff.py) finds the marker
# and the policy configuration's field names in the plain run's datagrams and
# neither in the secure run's, although the same samples were delivered (the
# probe verified the weights' CRC, the learner refused the marker episode as
# unknown). Skips (77) where no raw socket may be opened (needs CAP_NET_RAW).
# Usage: secure_wire_test.sh BIN SRC
source "$(dirname "$0")/../service/lib.sh"
source "$(dirname "$0")/lib.sh"
D=73
LO=$((7400 + 250 * D))
HI=$((LO + 249))
MARK=plaintext_marker_$$
make_dataset
make_config "$DIR/cfg.yaml"
for mode in plain secure; do
  R="$DIR/$mode"
  RUN=sec_wire_${mode}_$$
  if [ $mode = secure ]; then
    identities "$R" --run "$RUN" --actors 1
    L=$(as "$R/security" learner)
    A=$(as "$R/security" actor-0)
  else
    L=$(plain)
    A=$(plain)
  fi
  start sniff-$mode python3 "$SRC/tests/security/sniff.py" $LO $HI 120 "$MARK" depth_channels
  wait_for "$DIR/sniff-$mode.log" 'capturing\|SKIP' 10
  if grep -q SKIP "$DIR/sniff-$mode.log"; then cat "$DIR/sniff-$mode.log"; exit $SKIP; fi
  start learner-$mode $L "$BIN/law-learner" --config "$DIR/cfg.yaml" --run-dir "$R" --domain $D --run "$RUN"
  check "$mode: the learner publishes weights version 0" "wait_for $DIR/learner-$mode.log 'published weights version 0' 60"
  $A "$WIRE" --domain $D --run "$RUN" read-weights --timeout 20 > "$DIR/probe-$mode.log" 2>&1
  check "$mode: the probe receives the weights and verifies their CRC" "grep -q 'weights version 0 .* verified' $DIR/probe-$mode.log"
  $A "$WIRE" --domain $D --run "$RUN" inject --kind valid --episode "$MARK" --actor-id 0 --run-id "$(run_id "$R")" \
    > "$DIR/inject-$mode.log" 2>&1
  check "$mode: the marker trajectory reaches the learner" "wait_for $DIR/learner-$mode.log 'refused a trajectory from actor 0 (episode)' 10"
  kill -TERM "${PIDS[sniff-$mode]}"
  wait_exit sniff-$mode 10
  kill -TERM "${PIDS[learner-$mode]}"
  wait_exit learner-$mode 30
  read -r _ n _ bytes marks fields < <(tail -1 "$DIR/sniff-$mode.log")
  echo "$mode capture: $(tail -1 "$DIR/sniff-$mode.log")"
  weights=$(sed -n 's/.*published weights version 0 (\([0-9]*\) bytes.*/\1/p' "$DIR/learner-$mode.log")
  check "$mode: the capture holds the weights' bytes ($bytes >= $weights)" "[ ${bytes:-0} -ge ${weights:-1} ]"
  if [ $mode = plain ]; then
    check "plain: the marker and the policy config's field names are on the wire" "[ '$marks' != '$MARK=0' ] && [ '$fields' != 'depth_channels=0' ]"
  else
    check "secure: neither the marker nor the policy config's field names are on the wire" "[ '$marks' = '$MARK=0' ] && [ '$fields' = 'depth_channels=0' ]"
  fi
done
finish secure_wire_test
