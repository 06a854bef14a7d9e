#!/usr/bin/env bash
# A network partition between actors and the learner, over real interfaces:
# the learner and three actors each in their own network namespace, joined by
# veth pairs to a bridge, DDS by deploy/cyclonedds/lan.xml with unicast
# discovery, a sync run of 2 iterations. Once actors 0 and 1 have had episodes
# acked, their links go down for at least PARTITION seconds (default 20) and
# until the learner has trained iteration 0 with actor 2's episodes alone
# (Cyclone's 3 s lease expires on both sides); then they come back up. Checks:
# during the partition nothing of actors 0 and 1 reaches the store while actor
# 2's episodes do; the learner counts 0 and 1 as gone (its metrics list only
# actor 2) and trains without waiting drain_seconds for them; 0 and 1 keep
# collecting into their outboxes until their bound (service.outbox_bytes), then
# stop (back-pressure); after the links return they rejoin, deliver what they
# held, and every episode an actor finished is stored exactly once (counts per
# actor from the actors' own logs vs the store, no duplicate key, each actor's
# seqs 0..N-1 without a gap). Prints the figures (docs/RELIABILITY.md, "Many
# hosts and partitions"). Needs root and ip netns (else skipped, 77).
# Usage: netns_partition_test.sh BIN SRC
source "$2/tests/service/lib.sh"
source "$(dirname "$0")/netns_lib.sh"
netns_require
PARTITION=${PARTITION:-20}
D=76 # this test's DDS domain (the namespaces isolate it anyway)
URI="file://$SRC/deploy/cyclonedds/lan.xml"
BOUND=${BOUND:-150000} # service.outbox_bytes: about 5 episodes of the tiny config
make_dataset
make_config "$DIR/cfg.yaml" "service: {resend_seconds: 2, drain_seconds: 60, outbox_bytes: $BOUND}"
sed -i 's/update_size: 8/update_size: 16/' "$DIR/cfg.yaml"
netns_up L A0 A1 A2 || { echo "FAILED: could not set up the namespaces"; exit 1; }
RUN="$DIR/run"

# in_ns NAME HOST PEERS CMD...: start CMD in HOST's namespace with the LAN config.
in_ns() {
  local name="$1" host="$2" peers="$3"
  shift 3
  start "$name" ip netns exec "$(ns_name "$host")" env CYCLONEDDS_URI="$URI" LAW_DDS_ADDRESS="$(ns_addr "$host")" \
    LAW_DDS_PEERS="$peers" "$@"
}
in_ns learner L "$(ns_addr A0),$(ns_addr A1),$(ns_addr A2)" "$BIN/law-learner" --config "$DIR/cfg.yaml" \
  --run-dir "$RUN" --domain $D --run "part$$"
for a in 0 1 2; do
  in_ns actor$a A$a "$(ns_addr L)" "$BIN/law-actor" --config "$DIR/cfg.yaml" --run-dir "$RUN" --actor-id $a \
    --domain $D --run "part$$"
done
for a in 0 1 2; do
  check "actor $a finds the learner across the bridge" "wait_for $DIR/actor$a.log 'collecting from draw' 60"
done
# acked A: episodes actor A finished minus those in its outbox (its newest metrics line).
acked() { tail -n 1 "$RUN/metrics/actor-$1.jsonl" 2> /dev/null | python3 -c "import json,sys; d=json.load(sys.stdin); print(d['episodes'] - d['outbox'])" 2> /dev/null || echo 0; }
for _ in $(seq 1 300); do
  [ "$(acked 0)" -ge 1 ] && [ "$(acked 1)" -ge 1 ] && break
  sleep 0.2
done
bytes_L0=$(ns_bytes L)
t_down=$(date +%s.%N)
link_down A0
link_down A1
echo "partition: links of actors 0 and 1 down (acked so far: $(acked 0) and $(acked 1))"
sleep "$PARTITION"
for _ in $(seq 1 90); do grep -q 'iteration 0: trained' "$DIR/learner.log" && break; sleep 1; done
t_up=$(date +%s.%N)
link_up A0
link_up A1
echo "partition: links up after $(python3 -c "print(round($t_up - $t_down, 1))") s"
check "the learner's eth0 carried the DDS traffic" "[ \$(ns_bytes L) -gt $bytes_L0 ]"
wait_exit learner 240
rc=$?
check "the learner completes the schedule and exits 0" "[ $rc -eq 0 ] && [ -e $RUN/checkpoints/ckpt-000002.law ]"
for a in 0 1 2; do
  wait_exit actor$a 90
  rc=$?
  check "actor $a flushes and exits 0" "[ $rc -eq 0 ] && grep -q 'every trajectory is durable' $DIR/actor$a.log"
done

# The figures: the store (its records in arrival order), the actors' metrics
# (a line a second: outbox, state, episodes) and the learner's (stored, live actors).
"$BIN/law" store list --run-dir "$RUN" | grep -v '^#' > "$DIR/list.txt"
stat_json "$RUN" > "$DIR/stats.json"
for a in 0 1 2; do
  sed -n 's/.*every trajectory is durable (\([0-9]*\) episodes.*/\1/p' "$DIR/actor$a.log" > "$DIR/flushed-$a.txt"
done
python3 - "$RUN" "$t_down" "$t_up" "$BOUND" "$DIR" > "$DIR/figures.json" << 'PY'
import json, struct, sys
run, t_down, t_up, bound, d = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
lines = lambda p: [json.loads(l) for l in open(p) if l.strip()]
stats = json.load(open(d + "/stats.json"))
# The store's frames (magic, version, length u64, 2 CRCs, payload): the largest record.
blob, off, largest = open(run + "/trajectories.log", "rb").read(), 0, 0
while off + 24 <= len(blob):
    n = struct.unpack_from("<Q", blob, off + 8)[0]
    largest, off = max(largest, n), off + 24 + n
keys = [l.split() for l in open(d + "/list.txt")]  # index iteration actor run seq version episode
lm = lines(run + "/metrics/learner.jsonl")
# Store records that arrived during the partition: between the learner's count
# a second after the links went down and its count when they came back up.
s_down = next(x["stored"] for x in lm if x["t"] >= t_down + 1)
s_up = [x["stored"] for x in lm if x["t"] <= t_up][-1]
during = [k[2] for k in keys[s_down:s_up]]
gone = [x for x in lm if t_down + 11 <= x["t"] <= t_up]  # its metrics list actors heard from within 10 s
out = {"partition_s": round(t_up - t_down, 1), "bound_bytes": bound, "largest_record_bytes": largest,
       "stored": stats["trajectories"], "duplicates_in_store": stats["duplicates"],
       "stored_during": {a: during.count(a) for a in "012"},
       "iterations_trained_during": [x["iteration"] for x in lm if x["t"] <= t_up][-1] -
                                    next(x["iteration"] for x in lm if x["t"] >= t_down),
       "learner_lines_during": len(gone),
       "learner_lines_only_2": sum(1 for x in gone if sorted(x["actors"]) == ["2"]),
       "wire_duplicates_dropped": lm[-1]["duplicates"]}
for a in "012":
    m = lines(f"{run}/metrics/actor-{a}.jsonl")
    inside = [x for x in m if t_down <= x["t"] <= t_up]
    seqs = sorted(int(k[4]) for k in keys if k[2] == a)
    flushed = open(f"{d}/flushed-{a}.txt").read().strip()
    out["actor" + a] = {
        "held_max": max((x["outbox"] for x in inside), default=0),
        "held_at_link_up": inside[-1]["outbox"] if inside else 0,
        "held_bytes_max": max((x["outbox_bytes"] for x in inside), default=0),
        "backpressure_s": sum(1 for x in inside if x["state"] == "waiting for learner"),
        # Seconds from the links' return until its outbox was empty.
        "drained_after_s": next((round(x["t"] - t_up, 1) for x in m if x["t"] > t_up and x["outbox"] == 0), None),
        "finished": int(flushed) if flushed else -1,
        "stored": len(seqs),
        "seqs_without_gap": seqs == list(range(len(seqs))),
    }
print(json.dumps(out))
PY
cat "$DIR/figures.json"
fig() { python3 -c "import json; d=json.load(open('$DIR/figures.json')); print(d$1)"; }
check "during the partition nothing of actors 0 and 1 reached the store, $(fig "['stored_during']['2']") of actor 2's episodes did" \
  "[ $(fig "['stored_during']['0']") -eq 0 ] && [ $(fig "['stored_during']['1']") -eq 0 ] && [ $(fig "['stored_during']['2']") -gt 0 ]"
check "the learner counted actors 0 and 1 as gone, actor 2 as live ($(fig "['learner_lines_only_2']") of $(fig "['learner_lines_during']") metrics lines)" \
  "[ $(fig "['learner_lines_during']") -ge 5 ] && [ $(fig "['learner_lines_only_2']") -eq $(fig "['learner_lines_during']") ]"
check "it trained an iteration during the partition, without waiting drain_seconds for them" \
  "[ $(fig "['iterations_trained_during']") -ge 1 ] && ! grep -q 'did not pause in' $DIR/learner.log"
for a in 0 1; do
  f="['actor$a']"
  check "actor $a held episodes during the partition ($(fig "$f['held_max']") at most, $(fig "$f['held_at_link_up']") at link-up)" \
    "[ $(fig "$f['held_at_link_up']") -gt 0 ]"
  check "actor $a stopped collecting at its bound: $(fig "$f['held_bytes_max']") bytes held, bound $BOUND + 2 envs x $(fig "['largest_record_bytes']"); back-pressure $(fig "$f['backpressure_s']") s" \
    "[ $(fig "$f['held_bytes_max']") -gt $BOUND ] && [ $(fig "$f['held_bytes_max']") -le \$(( $BOUND + 2 * $(fig "['largest_record_bytes']") )) ] && [ $(fig "$f['backpressure_s']") -ge 3 ]"
  check "actor $a delivered what it held after the links returned (outbox empty $(fig "$f['drained_after_s']") s after)" \
    "[ '$(fig "$f['drained_after_s']")' != None ]"
done
for a in 0 1 2; do
  f="['actor$a']"
  check "actor $a: each of the $(fig "$f['finished']") episodes it finished is stored once, seqs 0..N-1 without a gap" \
    "[ $(fig "$f['finished']") -eq $(fig "$f['stored']") ] && [ $(fig "$f['seqs_without_gap']") = True ]"
done
check "no duplicate key in the store (lost 0, doubled 0)" "[ $(fig "['duplicates_in_store']") -eq 0 ]"
finish netns_partition_test
