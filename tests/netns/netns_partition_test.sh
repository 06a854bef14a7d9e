#!/usr/bin/env bash
# A network partition between the actors and the learner, over real
# interfaces: the learner and two actors each in their own network namespace,
# joined by veth pairs to a bridge, DDS by deploy/cyclonedds/lan.xml with
# unicast discovery, a sync run of 2 iterations of 200 episodes. As soon as
# an actor has its first ack (iteration 0 is collecting), its link goes down;
# both stay down for PARTITION seconds (default 20; Cyclone's 3 s lease
# expires on both sides), then come back up (CUT=learner: the learner's link
# instead, once both actors have their ack). Checks: during the partition
# nothing reaches the store; the learner counts both actors as gone (its log:
# 0 live actors; its metrics list none); the actors keep collecting into
# their outboxes up to their bound (service.outbox_bytes), then stop
# (back-pressure); after the links return they rejoin and deliver what they
# held, the run completes, and every episode an actor finished is stored
# exactly once (counts per actor from the actors' own logs vs the store, no
# duplicate key, each actor's seqs 0..N-1 without a gap). Prints the figures
# (docs/RELIABILITY.md, "Many hosts and partitions"). Needs root and ip netns
# (else skipped, 77). Also RESEND (service.resend_seconds, 2) and BOUND
# (service.outbox_bytes, 400000).
# Usage: netns_partition_test.sh BIN SRC
source "$2/tests/service/lib.sh"
source "$(dirname "$0")/netns_lib.sh"
netns_require
PARTITION=${PARTITION:-20}
CUT=${CUT:-actors} # whose links go down: the actors' (each at its first ack), or the learner's
D=76 # this test's DDS domain (the namespaces isolate it anyway)
URI="file://$SRC/deploy/cyclonedds/lan.xml"
BOUND=${BOUND:-400000} # service.outbox_bytes: a few of the tiny config's episodes
make_dataset
RESEND=${RESEND:-2} # service.resend_seconds
make_config "$DIR/cfg.yaml" "service: {resend_seconds: $RESEND, drain_seconds: 60, outbox_bytes: $BOUND}"
sed -i 's/update_size: 8, epochs: 2/update_size: 200, epochs: 1/' "$DIR/cfg.yaml"
netns_up L A0 A1 || { echo "FAILED: could not set up the namespaces"; exit 1; }
RUN="$DIR/run"

# in_ns NAME HOST PEERS CMD...: start CMD in HOST's namespace with the LAN config.
in_ns() {
  local name="$1" host="$2" peers="$3"
  shift 3
  start "$name" ip netns exec "$(ns_name "$host")" env CYCLONEDDS_URI="$URI" LAW_DDS_ADDRESS="$(ns_addr "$host")" \
    LAW_DDS_PEERS="$peers" "$@"
}
in_ns learner L "$(ns_addr A0),$(ns_addr A1)" "$BIN/law-learner" --config "$DIR/cfg.yaml" \
  --run-dir "$RUN" --domain $D --run "part$$"
for a in 0 1; do
  in_ns actor$a A$a "$(ns_addr L)" "$BIN/law-actor" --config "$DIR/cfg.yaml" --run-dir "$RUN" --actor-id $a \
    --domain $D --run "part$$"
done
# The tiny config's iteration 0 (beta 1: the expert acts, no policy) runs at
# up to a hundred episodes a second per actor: each actor's link goes down as
# soon as it has its first ack ("collecting from draw": its status reached the
# learner and the learner's ack came back), well before iteration 0's 200
# episodes are in.
declare -A DOWN=()
for _ in $(seq 1 1200); do
  for a in 0 1; do
    if [ -z "${DOWN[$a]:-}" ] && grep -q 'collecting from draw' "$DIR/actor$a.log"; then
      [ "$CUT" = actors ] && link_down A$a
      DOWN[$a]=$(date +%s.%N)
    fi
  done
  [ ${#DOWN[@]} -eq 2 ] && break
  sleep 0.05
done
for a in 0 1; do check "actor $a found the learner across the bridge" "[ -n '${DOWN[$a]:-}' ]"; done
[ "$CUT" = learner ] && link_down L && DOWN[L]=$(date +%s.%N)
t_down=$(printf '%s\n' "${DOWN[@]}" | sort -n | tail -n 1)  # both actors cut off from here
echo "partition: links of actors 0 and 1 down"
sleep "$PARTITION"
t_up=$(date +%s.%N)
if [ "$CUT" = learner ]; then link_up L; else link_up A0; link_up A1; fi
echo "partition: links up after $(python3 -c "print(round($t_up - $t_down, 1))") s"
wait_exit learner 240
rc=$?
check "the learner completes the schedule and exits 0" "[ $rc -eq 0 ] && [ -e $RUN/checkpoints/ckpt-000002.law ]"
for a in 0 1; do
  wait_exit actor$a 90
  rc=$?
  check "actor $a flushes and exits 0" "[ $rc -eq 0 ] && grep -q 'every trajectory is durable' $DIR/actor$a.log"
done

check "the actors' eth0 carried the traffic ($(ns_bytes A0) and $(ns_bytes A1) bytes)" \
  "[ \$(ns_bytes A0) -gt 1000000 ] && [ \$(ns_bytes A1) -gt 1000000 ]"

# The figures: the store (its records in arrival order), the actors' metrics
# (a line a second: outbox, state, episodes) and the learner's (stored, live actors).
"$BIN/law" store list --run-dir "$RUN" | grep -v '^#' > "$DIR/list.txt"
stat_json "$RUN" > "$DIR/stats.json"
for a in 0 1; do
  sed -n 's/.*every trajectory is durable (\([0-9]*\) episodes.*/\1/p' "$DIR/actor$a.log" > "$DIR/flushed-$a.txt"
done
python3 - "$RUN" "$t_down" "$t_up" "$BOUND" "$DIR" << 'PY'
import json, struct, sys
run, t_down, t_up, bound, d = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
lines = lambda p: [json.loads(l) for l in open(p) if l.strip()]
stats = json.load(open(d + "/stats.json"))
# The store's frames (magic "LAWT", version, length u64, 2 CRCs, payload; a
# batch may be padded with zeros to a 4 KiB boundary): the largest record.
blob, off, largest = open(run + "/trajectories.log", "rb").read(), 0, 0
while off + 24 <= len(blob):
    if blob[off:off + 4] == b"LAWT":
        n = struct.unpack_from("<Q", blob, off + 8)[0]
        largest, off = max(largest, n), off + 24 + n
    else:
        off = (off // 4096 + 1) * 4096
keys = [l.split() for l in open(d + "/list.txt")]  # index iteration actor run seq version episode
lm = lines(run + "/metrics/learner.jsonl")
# The learner's store count a second after the links went down and when they came back up.
s_down = next(x["stored"] for x in lm if x["t"] >= t_down + 1)
s_up = [x["stored"] for x in lm if x["t"] <= t_up][-1]
gone = [x for x in lm if t_down + 11 <= x["t"] <= t_up]  # its metrics list actors heard from within 10 s
f = {"partition_s": round(t_up - t_down, 1), "bound_bytes": bound, "largest_record_bytes": largest,
     "stored": stats["trajectories"], "duplicates_in_store": stats["duplicates"],
     "stored_at_link_down": s_down, "stored_during": s_up - s_down,
     "iteration_at_link_up": [x["iteration"] for x in lm if x["t"] <= t_up][-1],
     "learner_lines_during": len(gone), "learner_lines_no_actor": sum(1 for x in gone if not x["actors"]),
     "wire_duplicates_dropped": lm[-1]["duplicates"]}
for a in "01":
    m = lines(f"{run}/metrics/actor-{a}.jsonl")
    inside = [x for x in m if t_down <= x["t"] <= t_up]
    seqs = sorted(int(k[4]) for k in keys if k[2] == a)
    flushed = open(f"{d}/flushed-{a}.txt").read().split()
    f["actor" + a] = {
        "stored_before": sum(1 for k in keys[:s_down] if k[2] == a),
        "held_max": max((x["outbox"] for x in inside), default=0),
        "held_at_link_up": inside[-1]["outbox"] if inside else 0,
        "held_bytes_max": max((x["outbox_bytes"] for x in inside), default=0),
        "backpressure_s": sum(1 for x in inside if x["state"] == "waiting for learner"),
        # Seconds from the links' return until its outbox was empty.
        "delivered_after_s": next((round(x["t"] - t_up, 1) for x in m if x["t"] > t_up and x["outbox"] == 0), -1),
        "finished": int(flushed[0]) if flushed else -1,
        "stored": len(seqs),
        "seqs_without_gap": int(seqs == list(range(len(seqs)))),
    }
print(json.dumps(f))
# The same figures as shell variables (F_actor0_held_max=...), for the checks.
with open(d + "/figures.sh", "w") as out:
    for k, v in f.items():
        for kk, vv in (v.items() if isinstance(v, dict) else [(None, v)]):
            out.write(f"F_{k}{'_' + kk if kk else ''}={vv}\n")
PY
source "$DIR/figures.sh"
check "during the partition nothing reached the store ($F_stored_during records; $F_stored_at_link_down before it)" \
  "[ $F_stored_during -eq 0 ] && [ $F_iteration_at_link_up -eq 0 ]"
check "the learner counted both actors as gone (0 live actors in its log; $F_learner_lines_no_actor of $F_learner_lines_during metrics lines list no actor)" \
  "grep -q '; 0 live actors)' $DIR/learner.log && [ $F_learner_lines_during -ge 5 ] && [ $F_learner_lines_no_actor -eq $F_learner_lines_during ]"
for a in 0 1; do
  eval "held=\$F_actor${a}_held_at_link_up max=\$F_actor${a}_held_max bytes=\$F_actor${a}_held_bytes_max bp=\$F_actor${a}_backpressure_s"
  eval "after=\$F_actor${a}_delivered_after_s fin=\$F_actor${a}_finished st=\$F_actor${a}_stored gap=\$F_actor${a}_seqs_without_gap"
  check "actor $a held episodes during the partition ($max at most, $held at link-up)" "[ $held -gt 0 ]"
  check "actor $a stopped collecting at its bound: $bytes bytes held (bound $BOUND, + 2 envs x $F_largest_record_bytes), back-pressure $bp s" \
    "[ $bytes -gt $BOUND ] && [ $bytes -le $((BOUND + 2 * F_largest_record_bytes)) ] && [ $bp -ge $((PARTITION / 2)) ]"
  check "actor $a delivered what it held after the links returned (outbox empty $after s after)" \
    "[ '$after' != -1 ]"
  check "actor $a: each of the $fin episodes it finished is stored once ($st), seqs 0..N-1 without a gap" \
    "[ $fin -gt 0 ] && [ $fin -eq $st ] && [ $gap -eq 1 ]"
done
check "no duplicate key in the store (lost 0, doubled 0; $F_wire_duplicates_dropped resent copies dropped by the learner)" \
  "[ $F_duplicates_in_store -eq 0 ] && [ $(( $(cat $DIR/flushed-0.txt) + $(cat $DIR/flushed-1.txt) )) -eq $F_stored ]"
finish netns_partition_test
