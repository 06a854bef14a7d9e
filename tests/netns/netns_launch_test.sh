#!/usr/bin/env bash
# deploy/launch.sh across hosts that are network namespaces: a learner host and
# two actor hosts, each its own namespace with its own address, joined by veth
# pairs to a bridge, reached through tests/netns/nsrsh.sh (LAW_RSH: ssh's
# calling convention), so every DDS packet goes over a real interface:
#  1. --dry-run prints one command per host (the learner on the first, actors
#     with ids 0 and 1 on the others, unicast peers; none with --multicast),
#     and bad hosts files are refused;
#  2. a DAgger iteration end to end with unicast discovery: the launcher exits
#     0, each process's log and metrics are gathered into RUN/ (logs/,
#     metrics/, store-stats.json), every episode the actors finished is
#     stored once, each actor host's eth0 carried the traffic and joined no
#     multicast group;
#  3. the same run stopped by SIGTERM to the launcher (its remote processes
#     stop by their pid files), then continued with --resume --multicast to
#     the end: discovery by multicast (each eth0 joined Cyclone's group
#     239.255.0.1), exactly once across the stop.
# What is not tested: ssh itself (LAW_RSH replaces it), hosts without a
# shared file system (the gathering copies through a temporary directory, but
# here the files are the same), host name resolution (the hosts file gives
# addresses). Needs root and ip netns (else skipped, 77).
# Usage: netns_launch_test.sh BIN SRC
source "$2/tests/service/lib.sh"
source "$(dirname "$0")/netns_lib.sh"
netns_require
D=77
make_dataset
make_config "$DIR/cfg.yaml" "service: {resend_seconds: 2}"
netns_up L A B || { echo "FAILED: could not set up the namespaces"; exit 1; }
export LAW_RSH="$SRC/tests/netns/nsrsh.sh"
printf '# learner first\n%s %s\n%s %s  # actor host\n\n%s %s\n' "$(ns_name L)" "$(ns_addr L)" \
  "$(ns_name A)" "$(ns_addr A)" "$(ns_name B)" "$(ns_addr B)" > "$DIR/hosts"
LAUNCH=("$SRC/deploy/launch.sh" "$DIR/hosts" --config "$DIR/cfg.yaml" --domain $D --bin "$BIN")

# --- 1. dry run, bad hosts files.
"${LAUNCH[@]}" --run-dir "$DIR/dry" --dry-run > "$DIR/dry.txt" 2>&1
rc=$?
check "dry run: exit 0, three commands" "[ $rc -eq 0 ] && [ \$(grep -c '^[a-z0-9-]*@' $DIR/dry.txt) -eq 3 ]"
check "dry run: the learner on the first host, unicast peers the actor hosts" \
  "grep '^learner@$(ns_name L): ' $DIR/dry.txt | grep -q 'LAW_DDS_ADDRESS=$(ns_addr L) LAW_DDS_PEERS=$(ns_addr A),$(ns_addr B) LAW_DDS_MULTICAST=false .*law-learner '"
check "dry run: actors 0 and 1 on the other hosts, peer the learner" \
  "grep '^actor-0@$(ns_name A): ' $DIR/dry.txt | grep -q 'LAW_DDS_ADDRESS=$(ns_addr A) LAW_DDS_PEERS=$(ns_addr L) .*law-actor .*--actor-id 0' &&
   grep '^actor-1@$(ns_name B): ' $DIR/dry.txt | grep -q 'LAW_DDS_ADDRESS=$(ns_addr B) LAW_DDS_PEERS=$(ns_addr L) .*law-actor .*--actor-id 1'"
check "dry run: nothing started, nothing written" "[ ! -e $DIR/dry ]"
"${LAUNCH[@]}" --run-dir "$DIR/dry" --dry-run --multicast --actors-per-host 2 > "$DIR/dry-mc.txt" 2>&1
check "dry run --multicast --actors-per-host 2: no peers, actors 0-3" \
  "[ \$(grep -c 'LAW_DDS_PEERS= LAW_DDS_MULTICAST=true' $DIR/dry-mc.txt) -eq 5 ] && grep -q '^actor-3@$(ns_name B): ' $DIR/dry-mc.txt"
head -n 2 "$DIR/hosts" | tail -n 1 > "$DIR/hosts1"
"$SRC/deploy/launch.sh" "$DIR/hosts1" --dry-run > "$DIR/bad1.txt" 2>&1
rc1=$?
printf 'h1 10.0.0.1\nh2 10.0.0\n' > "$DIR/hosts2"
"$SRC/deploy/launch.sh" "$DIR/hosts2" --dry-run > "$DIR/bad2.txt" 2>&1
rc2=$?
check "a hosts file of one host, or with a bad address, is refused with the reason" \
  "[ $rc1 -eq 2 ] && grep -q 'needs at least 2 hosts' $DIR/bad1.txt && [ $rc2 -eq 2 ] && grep -q \"hosts2:2: '10.0.0' is not an IPv4 address\" $DIR/bad2.txt"

# exactly_once RUN LABEL: the actors' own counts (their gathered logs) against the store's.
exactly_once() {
  local run="$1" label="$2" stats n sent
  stats=$(cat "$run/store-stats.json" 2> /dev/null)
  n=$(echo "$stats" | json_get "['trajectories']" 2> /dev/null)
  sent=$(flushed_episodes "$run"/logs/actor-0.log "$run"/logs/actor-1.log)
  check "$label: every episode the actors finished ($sent) is stored once (${n:-?}, gathered store-stats.json)" \
    "[ -n '$n' ] && [ $sent -gt 0 ] && [ $sent -eq $n ] && [ \"\$(echo '$stats' | json_get \"['duplicates']\")\" = 0 ]"
}

# --- 2. one DAgger iteration over unicast.
bA=$(ns_bytes A) bB=$(ns_bytes B)
RUN="$DIR/uni"
start launch-uni "${LAUNCH[@]}" --run-dir "$RUN" --set dagger.iterations=1
wait_for "$RUN/logs/actor-1.log" 'collecting from draw' 60
groups_uni="$(ns_groups L) $(ns_groups A) $(ns_groups B)"
wait_exit launch-uni 180
rc=$?
check "unicast: the launcher exits 0 when the learner is done" "[ $rc -eq 0 ] && grep -q '^launch: done' $DIR/launch-uni.log"
check "unicast: the learner ran in its namespace and completed iteration 0" \
  "grep -q 'iteration 0: trained' $RUN/logs/learner.log && [ -e $RUN/checkpoints/ckpt-000001.law ]"
for a in 0 1; do
  check "unicast: actor $a's log and metrics gathered into the run directory" \
    "grep -q 'every trajectory is durable' $RUN/logs/actor-$a.log && [ -s $RUN/metrics/actor-$a.jsonl ]"
done
check "unicast: the learner's metrics, train log and store stats gathered" \
  "[ -s $RUN/metrics/learner.jsonl ] && [ -s $RUN/train_log.jsonl ] && [ -s $RUN/store-stats.json ]"
exactly_once "$RUN" unicast
check "unicast: both actor hosts' eth0 carried the traffic ($(($(ns_bytes A) - bA)) and $(($(ns_bytes B) - bB)) bytes)" \
  "[ \$(( \$(ns_bytes A) - $bA )) -gt 100000 ] && [ \$(( \$(ns_bytes B) - $bB )) -gt 100000 ]"
check "unicast: no host joined a multicast group but all-hosts (${groups_uni// /, })" "[ -z \"\$(echo $groups_uni | tr ' ' '\\n' | grep -v '^224.0.0.1\$')\" ]"

# --- 3. SIGTERM to the launcher stops every host's process; --resume --multicast finishes.
RUN="$DIR/mc"
MC=(--run-dir "$RUN" --multicast --set dagger.iterations=2 --set dagger.update_size=40)
start launch-mc "${LAUNCH[@]}" "${MC[@]}"
check "multicast: the actors start collecting" "wait_for $RUN/logs/actor-1.log 'collecting from draw' 60"
for h in L A B; do
  check "multicast: host $h's eth0 joined 239.255.0.1" "ns_groups $h | grep -qw 239.255.0.1"
done
# SIGTERM once the learner trains iteration 0: the actors stop, then the
# learner. Training takes under a second, so the actors may already be
# collecting iteration 1 (or have finished it) when the signal comes: the
# learner stops at whichever iteration it is in.
wait_for "$RUN/logs/learner.log" 'train it 0:' 90
kill -TERM "${PIDS[launch-mc]}"
wait_exit launch-mc 90
rc=$?
check "SIGTERM: the launcher stops and exits 130" "[ $rc -eq 130 ] && grep -q 'launch: stopping' $DIR/launch-mc.log"
check "SIGTERM: the actors, then the learner were stopped through their pid files" \
  "grep -q 'signal: finishing' $RUN/logs/actor-0.log && grep -q 'signal: finishing' $RUN/logs/actor-1.log && grep -q 'stopped by a signal at iteration [12]' $RUN/logs/learner.log"
alive=""
for f in "$RUN"/pids/*.pid; do kill -0 "$(cat "$f")" 2> /dev/null && alive="$alive $(basename "$f")"; done
check "SIGTERM: no process of the run is left on any host (${alive:-none})" "[ -z '$alive' ]"
start launch-mc2 "${LAUNCH[@]}" "${MC[@]}" --resume
wait_exit launch-mc2 240
rc=$?
check "multicast --resume: the run completes its 2 iterations" \
  "[ $rc -eq 0 ] && [ -e $RUN/checkpoints/ckpt-000002.law ] && [ \$(grep -c 'every trajectory is durable' $RUN/logs/actor-0.log) -ge 1 ]"
# The actors' logs hold both launches: count the episodes of the final flush
# of each, plus those acked before the stop (flushed at SIGTERM too).
exactly_once "$RUN" "multicast, across the stop"
finish netns_launch_test
