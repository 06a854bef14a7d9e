#!/usr/bin/env bash
# The service benchmarks on loopback (law-learner, law-actor, law-wire-check,
# Cyclone's ddsperf), each figure beside a baseline measured in the same run.
# Writes OUT (default build/bench-service.json: [{"name", "value", "unit",
# "baseline"?, "ratio"?}]), which scripts/bench.sh merges into
# build/bench-results.json. Raw logs and metrics stay in build/bench-service/.
# Needs a build (scripts/setup.sh). Domain BENCH_DOMAIN (default 81); runs
# are named bench_*; every process it starts is killed by pid on exit.
#   1. ingest: N flood records (40 steps of 64x64 RGB-D) into a learner's
#      store (disk, and tmpfs where fdatasync is free) vs ddsperf pub/sub at
#      the same sample size (REPS interleaved rounds, medians) and vs
#      the disk's own direct-write rate for the same bytes (dd);
#   2. collection: labelled steps/s with 1, 2, 4 actors (BENCH_COLLECT_ACTORS;
#      beta 1; each actor's pool given nproc/K threads, at least 1) vs
#      `law sim replay` of the same run's stored trajectories at the same total
#      envs (the actors' own views, houses and paths, rendered with nothing
#      else: the fair baseline; COLLECT_REPS alternating rounds, medians), and
#      vs `law sim run` (a random agent in one house) at the same envs and size;
#   3. weights: publish-to-received to 4 readers (law-wire-check bcast) at the
#      CPU-default and paper sizes, and the real path (learner "published" to
#      actor "applied", ImportWeights included) at both sizes;
#   4. memory: actor RSS, learner RSS at N and 10N stored records;
#   5. secure: ingest,
#      weights (wire and real path) and a late joiner's first weights with DDS
#      Security, each beside the same measurement with the plain XML;
#   6. old (only with BENCH_OLD=DIR, a built checkout of an earlier commit:
#      DIR/build/bin, DIR/configs): ingest, collection with 2 actors and the
#      real weights path of this build, each beside the same measurement with
#      DIR's binaries and config, in interleaved rounds (medians).
set -euo pipefail
cd "$(dirname "$0")/.."
SRC=$PWD
BIN=$SRC/build/bin
OUT=${1:-build/bench-service.json}
D=${BENCH_DOMAIN:-81}
N=${BENCH_INGEST_N:-1000}            # flood records per ingest measurement (~0.8 GB)
ENVS=${BENCH_ACTOR_ENVS:-4}          # envs per actor in the collection runs
COLLECT_S=${BENCH_COLLECT_SECONDS:-20}
OLD=${BENCH_OLD:-}                    # a built checkout to compare against (section 6)
SECTIONS=${BENCH_SERVICE_SECTIONS:-ingest collect weights secure${OLD:+ old}}  # a subset re-runs only those
W=$SRC/build/bench-service
export CYCLONEDDS_URI="file://$SRC/deploy/cyclonedds/loopback.xml"
rm -rf "$W" /dev/shm/law-bench-service.$$
mkdir -p "$W"
SHM=/dev/shm/law-bench-service.$$
declare -A PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill -9 "$p" 2>/dev/null || true; done
  rm -rf "$SHM"
}
trap cleanup EXIT
start() {  # start NAME CMD...: background, log in $W/NAME.log
  local name="$1"
  shift
  "$@" > "$W/$name.log" 2>&1 &
  PIDS[$name]=$!
}
stop() {  # stop NAME...: SIGKILL (scratch runs: nothing to keep)
  for name in "$@"; do
    kill -9 "${PIDS[$name]}" 2>/dev/null || true
    wait "${PIDS[$name]}" 2>/dev/null || true
    unset "PIDS[$name]"
  done
}
wait_for() {  # wait_for FILE PATTERN SECONDS [NAME: give up when its process exits]
  for _ in $(seq 1 $(($3 * 10))); do
    grep -q "$2" "$1" 2>/dev/null && return 0
    [ -n "${4:-}" ] && ! kill -0 "${PIDS[$4]}" 2>/dev/null && break
    sleep 0.1
  done
  echo "bench-service: '$2' not in $1 within $3 s" >&2
  tail -n 20 "$1" >&2
  return 1
}
run_id() { python3 -c "import json; print(json.load(open('$1/run.json'))['run_id'])"; }
log() { echo "bench-service: $*" >&2; }

# A small dataset (2 houses, 40 train episodes), cached across runs.
DATA=$SRC/build/bench-service-data
if [ ! -e "$DATA/.done" ]; then
  log "generating the dataset in $DATA"
  rm -rf "$DATA"
  "$BIN/law" dataset gen --out "$DATA" --houses 2 --val-unseen-houses 0 --episodes-per-house 20 \
    --val-episodes-per-house 2 --seed 4 --two-floor-every 0 > "$W/dataset.log" 2>&1
  touch "$DATA/.done"
fi
CPU=(--config configs/cpu_default.yaml --set "dataset.dir=$DATA")
RESULTS=$W/results.jsonl
: > "$RESULTS"
emit() {  # emit NAME VALUE UNIT [BASELINE]
  python3 - "$@" >> "$RESULTS" <<'EOF'
import json, sys
a = sys.argv[1:]
e = {"name": a[0], "value": float(a[1]), "unit": a[2]}
if len(a) > 3 and float(a[3]) > 0:
    e["baseline"] = float(a[3]); e["ratio"] = e["value"] / e["baseline"]
print(json.dumps(e))
EOF
}

want() { [[ " $SECTIONS " == *" $1 "* ]]; }
# ---------------------------------------------------------------- 1. ingest
# start_learner NAME RUNDIR: a learner that stays collecting (update_size above anything flooded).
start_learner() {
  start "$1" "$BIN/law-learner" "${CPU[@]}" --set dagger.update_size=1000000 --run-dir "$2" --domain $D --run "bench_${1//-/_}"
  wait_for "$W/$1.log" "published weights version 0" 120 "$1"
}
# flood NAME RUN RUNDIR ACTOR COUNT [ARGS...]: prints "records_per_s mb_per_s" (acked, end to end) and the
# bytes per record. The N-record floods pass --pre-encode: the sender then only writes, as ddsperf's
# publisher does (on two cores an encoding thread would take CPU from the learner it measures).
flood() {
  "$BIN/law-wire-check" --domain $D --run "$2" flood --dataset "$DATA" --count "$5" --actor-id "$4" \
    --run-id "$(run_id "$3")" --steps 40 --size 64 "${@:6}" > "$W/$1.log" 2>&1 || { cat "$W/$1.log" >&2; return 1; }
  cat "$W/$1.log" >&2
}
acked() { sed -n "s/.*acked .* records\/s \([0-9.]*\) MB\/s.*/\1/p" "$W/$1.log"; }
acked_rps() { sed -n "s/.*acked [0-9]* records in [0-9.]* s: \([0-9.]*\) records\/s.*/\1/p" "$W/$1.log"; }
sent_mbs() { sed -n "s/.*sent .* records\/s \([0-9.]*\) MB\/s.*/\1/p" "$W/$1.log"; }
rec_bytes() { sed -n "s/.*sent [0-9]* records (\([0-9]*\) bytes each).*/\1/p" "$W/$1.log"; }
learner_rss() { python3 -c "
import json; l=[json.loads(x) for x in open('$1/metrics/learner.jsonl')]
print(max(x['rss_mb'] for x in l[-3:]))"; }
# The learner's own ingest_mb_per_s, mean over the seconds it was busy (not the first or last partial one).
busy_mbs() { python3 -c "
import json; l=[json.loads(x) for x in open('$1/metrics/learner.jsonl')]
b=[x['ingest_mb_per_s'] for x in l if x['ingest_trajectories_per_s']>0][1:-1]
print(sum(b)/len(b) if b else 0)"; }

# ddsperf_run TAG: reliable keep-all pub/sub at the flood's record size for 6 s;
# prints "samples_per_s MB_per_s", received, over the seconds that saw data.
ddsperf_run() {
  ddsperf -i $D -D 8 -k all sub > "$W/ddsperf-sub-$1.log" 2>&1 &
  PIDS[ddsperf-sub]=$!
  sleep 0.5
  ddsperf -i $D -D 6 -k all pub size "$BYTES" > "$W/ddsperf-pub-$1.log" 2>&1 || true
  wait "${PIDS[ddsperf-sub]}" || true
  unset "PIDS[ddsperf-sub]"
  python3 - "$W/ddsperf-sub-$1.log" "$BYTES" <<'EOF2'
import re, sys
pts = [(float(m.group(1)), int(m.group(2))) for m in
       re.finditer(r"\] (\d+\.\d+)\s+size \d+ total (\d+)", open(sys.argv[1]).read())]
pts = [p for p in pts if p[1] > 0]
# steady: from the first line with data to the last line whose total grew
last = max(i for i in range(len(pts)) if i == 0 or pts[i][1] > pts[i - 1][1])
(t0, n0), (t1, n1) = pts[0], pts[last]
rps = (n1 - n0) / (t1 - t0) if t1 > t0 else 0
print(rps, rps * int(sys.argv[2]) / 1e6)
EOF2
}
# stat KIND V...: the median (KIND med) or the largest (KIND max) of the values.
stat() { python3 -c "import statistics, sys; v = [float(x) for x in sys.argv[2:]]; print(statistics.median(v) if sys.argv[1] == 'med' else max(v))" "$@"; }
if want ingest; then
BYTES=821467  # 40 steps of 64x64 RGB-D (the flood's; checked against its own report below)
# ddsperf's rate is bimodal from one run to the next on this VM (1.2-1.5 or 3.7-5.2 k
# samples/s, whatever the CPU pinning), so one run of each says little: REPS rounds,
# each ddsperf, then a flood into the learner on disk, one into the learner on tmpfs
# and the disk's own rate, side by side; figures are medians (and the best of each).
REPS=${BENCH_INGEST_REPS:-5}
# The tmpfs learner is a new one each round, its store removed after: a store kept
# in RAM across rounds made each round slower (1.5 GB/s to 0.4 GB/s over 5 rounds:
# on this VM the first touch of never-used memory is expensive).
log "1. ingest: a learner on disk ($W/ingest), and one on tmpfs each round (fdatasync costs nothing there)"
start_learner learner-ingest "$W/ingest"
# The disk's own rate for the same bytes, written the way the store writes
# them (O_DIRECT, in pieces of a DDS take: 32 records), then fdatasync.
BS=$(( (32 * BYTES + 4095) / 4096 * 4096 ))
declare -a DP=() DPR=() DISK=() DISKR=() SHMB=() DDW=() SENT=()
for r in $(seq 1 "$REPS"); do
  read -r rps mbs < <(ddsperf_run "$r")
  DP+=("$mbs") DPR+=("$rps")
  flood flood-disk-$r bench_learner_ingest "$W/ingest" 1 "$N" --pre-encode --first-seq $(((r - 1) * N))
  [ "$r" = 1 ] && { sleep 2.5; RSS_N=$(learner_rss "$W/ingest"); }  # a metrics line after the flood
  start_learner learner-shm "$SHM/ingest"
  flood flood-shm-$r bench_learner_shm "$SHM/ingest" 1 "$N" --pre-encode
  stop learner-shm
  rm -rf "$SHM"
  DISK+=("$(acked flood-disk-$r)") DISKR+=("$(acked_rps flood-disk-$r)") SHMB+=("$(acked flood-shm-$r)")
  SENT+=("$(sent_mbs flood-disk-$r)")
  DDW+=("$(dd if=/dev/zero of="$W/ingest/dd.bin" bs=$BS count=$((N / 32)) oflag=direct conv=fdatasync 2>&1 |
    sed -n 's/^\([0-9]*\) bytes .* copied, \([0-9.]*\) s.*/\1 \2/p' | awk '{printf "%.1f", $1 / $2 / 1e6}')")
  rm -f "$W/ingest/dd.bin"
  log "1. ingest, round $r of $REPS: ddsperf $mbs MB/s; learner on disk ${DISK[-1]}, on tmpfs ${SHMB[-1]} MB/s; disk direct writes ${DDW[-1]} MB/s"
  [ $(( $(rec_bytes flood-disk-$r) - BYTES )) -le 16 ] || log "1. ingest: records are $(rec_bytes flood-disk-$r) bytes, ddsperf ran at $BYTES"
done
DP_MBS=$(stat med "${DP[@]}")
DD_MBS=$(stat med "${DDW[@]}")
CEIL=$(python3 -c "print(min($DP_MBS, $DD_MBS))")
emit service_ingest_mb_per_s "$(stat med "${DISK[@]}")" MB/s "$DP_MBS"
emit service_ingest_vs_disk_mb_per_s "$(stat med "${DISK[@]}")" MB/s "$DD_MBS"
emit service_ingest_vs_ceiling_mb_per_s "$(stat med "${DISK[@]}")" MB/s "$CEIL"
emit service_ingest_trajectories_per_s "$(stat med "${DISKR[@]}")" trajectories/s "$(stat med "${DPR[@]}")"
emit service_ingest_tmpfs_mb_per_s "$(stat med "${SHMB[@]}")" MB/s "$DP_MBS"
emit service_ingest_tmpfs_best_mb_per_s "$(stat max "${SHMB[@]}")" MB/s "$(stat max "${DP[@]}")"
emit service_ingest_disk_vs_tmpfs_mb_per_s "$(stat med "${DISK[@]}")" MB/s "$(stat med "${SHMB[@]}")"
emit service_flood_send_mb_per_s "$(stat med "${SENT[@]}")" MB/s "$DP_MBS"
emit disk_direct_write_mb_per_s "$DD_MBS" MB/s
emit ddsperf_mb_per_s "$DP_MBS" MB/s
emit ddsperf_min_mb_per_s "$(python3 -c "import sys; print(min(float(x) for x in sys.argv[1:]))" "${DP[@]}")" MB/s
emit ddsperf_max_mb_per_s "$(stat max "${DP[@]}")" MB/s
emit service_ingest_record_bytes "$BYTES" bytes
log "1. ingest: medians of $REPS rounds: ddsperf $DP_MBS, learner on disk $(stat med "${DISK[@]}"), on tmpfs $(stat med "${SHMB[@]}"), disk direct $DD_MBS MB/s"

log "4. memory: the learner's store grows to 10N ($((10 * N)) records)"
flood flood-10n bench_learner_ingest "$W/ingest" 2 $(((10 - REPS) * N))
sleep 2.5
RSS_10N=$(learner_rss "$W/ingest")
RSS_PEAK=$(python3 -c "import json; print(max(json.loads(x)['rss_mb'] for x in open('$W/ingest/metrics/learner.jsonl')))")
stop learner-ingest
emit service_learner_rss_10n_mb "$RSS_10N" MiB "$RSS_N"
emit service_learner_peak_rss_10n_mb "$RSS_PEAK" MiB "$RSS_N"
emit service_ingest_10n_mb_per_s "$(acked flood-10n)" MB/s "$DP_MBS"
emit service_ingest_learner_metric_mb_per_s "$(busy_mbs "$W/ingest")" MB/s "$DP_MBS"
rm -f "$W/ingest/trajectories.log"  # 1.6 GB of synthetic records
fi

# ---------------------------------------------------------------- 2. collection
SCENE=$(ls "$DATA"/scenes/procedural/*/*.glb | head -1)
# collect_run TAG K [keep]: K actors of ENVS envs and a learner that only collects, for
# COLLECT_S s; prints "learner_steps_per_s actor_steps_per_s actor_rss_mb" (steady state).
# The store is removed unless "keep" is given.
collect_run() {
  local tag=$1 K=$2 R="$W/$1" keep=${3:-}
  # Called as < <(collect_run ...): a subshell, which does not inherit the EXIT trap, so
  # it kills what it started itself when it exits early (a learner that never came up).
  local -A PIDS=()
  trap 'for p in "${PIDS[@]}"; do kill -9 "$p" 2> /dev/null; done' EXIT
  # Each actor gets its share of the cores for its simulators (as deploy/run-local.sh
  # gives each of its actors one thread on two cores): K actors' pools never hold
  # more compute threads than there are cores.
  local threads=$(( $(nproc) / K > 0 ? $(nproc) / K : 1 ))
  for a in $(seq 0 $((K - 1))); do
    start actor$a-$tag "$BIN/law-actor" "${CPU[@]}" --set collect.envs=$ENVS --set collect.threads=$threads \
      --run-dir "$R" --actor-id $a --domain $D --run "bench_$tag"
  done
  start learner-$tag "$BIN/law-learner" "${CPU[@]}" --set dagger.update_size=1000000 --run-dir "$R" --domain $D \
    --run "bench_$tag"
  wait_for "$W/learner-$tag.log" "published weights version 0" 120 learner-$tag
  sleep $((COLLECT_S + 6))
  stop learner-$tag $(for a in $(seq 0 $((K - 1))); do echo actor$a-$tag; done)
  # Steady state: the learner's lines from 5 s after the first stored record on.
  python3 - "$R" <<'EOF'
import json, sys, glob
r = sys.argv[1]
L = [json.loads(x) for x in open(f"{r}/metrics/learner.jsonl")]
first = next(x["t"] for x in L if x["stored"] > 0)
w = [x for x in L if x["t"] >= first + 5]
sps = sum(x["ingest_steps_per_s"] for x in w) / len(w)
asps, rss = 0.0, []
for f in glob.glob(f"{r}/metrics/actor-*.jsonl"):
    A = [json.loads(x) for x in open(f)]
    a = [x for x in A if x["t"] >= first + 5 and x.get("state") == "collecting"]
    asps += sum(x["steps_per_s"] for x in a) / max(1, len(a))
    rss += [x["rss_mb"] for x in a]
print(sps, asps, max(rss) if rss else 0)
EOF
  [ -n "$keep" ] || rm -f "$R/trajectories.log"  # GBs of scratch records (20 s at 7k steps/s: ~3 GB)
}
# The baselines move by 10-20% from one minute to the next on this VM, so the
# collection and its replay run COLLECT_REPS times, alternating, K by K; figures
# are medians, each ratio the median collection over the median replay.
COLLECT_REPS=${BENCH_COLLECT_REPS:-3}
want collect && for K in ${BENCH_COLLECT_ACTORS:-1 2 4}; do
  TOTAL=$((K * ENVS))
  LS=() AS=() RS=() RP=()
  for r in $(seq 1 "$COLLECT_REPS"); do
    log "2. collection: $K actor(s) x $ENVS envs, round $r of $COLLECT_REPS"
    tag=collect${K}r$r
    read -r LEARNER_SPS ACTOR_SPS ACTOR_RSS < <(collect_run $tag $K keep)
    # The same trajectories again, rendered only (the first 1,000 records: ~55k steps).
    "$BIN/law" sim replay --run-dir "$W/$tag" --dataset "$DATA" --split train --envs $TOTAL --records 1000 \
      > "$W/replay-$tag.log" 2>&1 || true
    rm -f "$W/$tag/trajectories.log"
    grep -q "; 0 of [0-9]* poses differ" "$W/replay-$tag.log" ||
      { log "replay $tag: poses differ from the store's or it failed ($W/replay-$tag.log)"; exit 1; }
    LS+=("$LEARNER_SPS") AS+=("$ACTOR_SPS") RS+=("$ACTOR_RSS")
    RP+=("$(sed -n 's/.*RGB: \([0-9.]*\) steps\/s.*/\1/p' "$W/replay-$tag.log")")
  done
  "$BIN/law" sim run --scene "$SCENE" --envs $TOTAL --steps $((TOTAL * 1500)) --width 64 --height 64 > "$W/sim$K.log" 2>&1
  SIM_SPS=$(sed -n 's/.*RGB-D: \([0-9.]*\) steps\/s.*/\1/p' "$W/sim$K.log")
  log "2. collection: $K actor(s): ${LS[*]} labelled steps/s; replay ${RP[*]}; law sim run $SIM_SPS"
  emit service_collect_${K}actor_steps_per_s "$(stat med "${LS[@]}")" steps/s "$SIM_SPS"
  emit service_collect_${K}actor_vs_replay_steps_per_s "$(stat med "${LS[@]}")" steps/s "$(stat med "${RP[@]}")"
  emit service_collect_${K}actor_actor_metric_steps_per_s "$(stat med "${AS[@]}")" steps/s
  emit service_actor_rss_${K}actor_mb "$(stat max "${RS[@]}")" MiB
done

# ---------------------------------------------------------------- 3. weights
# The real path: a sync run whose learner trains tiny iterations; each actor's
# "applied weights version V" against the learner's "published weights version V".
# weights_real NAME CONFIG ITERATIONS: emits nothing, leaves logs.
weights_real() {
  local name=$1 cfg=$2 its=$3 R="$W/$1"
  shift 3  # the rest: extra --set overrides for both
  for a in 0 1 2 3; do
    start $name-actor$a "$BIN/law-actor" --config "$cfg" --set "dataset.dir=$DATA" --set collect.envs=1 \
      --set collect.threads=1 "$@" --run-dir "$R" --actor-id $a --domain $D --run "bench_$name"
  done
  start $name-learner "$BIN/law-learner" --config "$cfg" --set "dataset.dir=$DATA" --set dagger.iterations=$its \
    --set dagger.update_size=2 --set dagger.epochs=1 --set dagger.batch_size=2 "$@" --run-dir "$R" --domain $D \
    --run "bench_$name"
  wait_for "$W/$name-learner.log" "schedule done" 300 $name-learner
  sleep 1
  stop $name-learner $name-actor0 $name-actor1 $name-actor2 $name-actor3
}
# latency FILES...: median and max over versions >= 1 of (applied - published), ms; and the weights bytes.
latency() {
  python3 - "$W/$1-learner.log" "$W/$1"-actor?.log <<'EOF'
import re, sys, statistics
def ms(h, m, s): return (int(h) * 3600 + int(m) * 60 + float(s)) * 1000
pub, size = {}, 0
for l in open(sys.argv[1]):
    m = re.match(r"\[(\d+):(\d+):([\d.]+)\].*published weights version (\d+) \((\d+) bytes", l)
    if m: pub[int(m.group(4))] = ms(*m.group(1, 2, 3)); size = int(m.group(5))
lat, per_version = [], {}
for f in sys.argv[2:]:
    for l in open(f):
        m = re.match(r"\[(\d+):(\d+):([\d.]+)\].*applied weights version (\d+)", l)
        if m and int(m.group(4)) >= 1 and int(m.group(4)) in pub:
            d = ms(*m.group(1, 2, 3)) - pub[int(m.group(4))]
            lat.append(d); per_version.setdefault(int(m.group(4)), []).append(d)
all4 = [max(v) for v in per_version.values() if len(v) == 4]
print(statistics.median(lat) if lat else 0, statistics.median(all4) if all4 else 0, size, len(lat))
EOF
}
# bcast NAME BYTES COUNT INTERVAL: 4 read-weights processes, publish-to-received.
bcast() {
  local name=$1
  for a in 0 1 2 3; do
    start $name-r$a "$BIN/law-wire-check" --domain $D --run "bench_$name" read-weights --count "$3" --timeout 120
  done
  "$BIN/law-wire-check" --domain $D --run "bench_$name" bcast --bytes "$2" --count "$3" --readers 4 \
    --interval "$4" --hold 2 > "$W/$name-pub.log" 2>&1
  for a in 0 1 2 3; do wait "${PIDS[$name-r$a]}" || log "$name reader $a: $(tail -1 "$W/$name-r$a.log")"; unset "PIDS[$name-r$a]"; done
  python3 - "$W/$name-pub.log" "$W/$name"-r?.log <<'EOF'
import re, sys, statistics
pub = {int(m.group(1)): float(m.group(2)) for m in re.finditer(r"publish (\d+) bytes \d+ unix ([\d.]+)", open(sys.argv[1]).read())}
got = {}
for f in sys.argv[2:]:
    for m in re.finditer(r"received version (\d+) bytes \d+ crc \w+ verified unix ([\d.]+)", open(f).read()):
        got.setdefault(int(m.group(1)), []).append((float(m.group(2)) - pub[int(m.group(1))]) * 1000)
lat = [d for v in got.values() for d in v]
all4 = [max(v) for v in got.values() if len(v) == 4]
print(statistics.median(lat) if lat else 0, statistics.median(all4) if all4 else 0, len(lat))
EOF
}

if want weights; then
log "3. weights: real path at the CPU default (4 actors, 2 tiny iterations)"
weights_real wcpu configs/cpu_default.yaml 2
read -r CPU_REAL CPU_REAL4 CPU_BYTES CPU_N < <(latency wcpu)
log "3. weights: real path at the paper's sizes (4 actors, 2 tiny iterations)"
# Episodes cut at 10 steps: in sync mode every actor's running episode is drained
# and trained on (13 records here), at ~2-5 samples/s at the paper's sizes. Two
# iterations, as at the CPU default: the last version is published with the stop,
# and an actor that takes the stop first flushes without applying it; version 1
# is applied before the actors collect iteration 1.
weights_real wpaper configs/paper.yaml 2 --set collect.max_steps=10
read -r PAPER_REAL PAPER_REAL4 PAPER_BYTES PAPER_N < <(latency wpaper)
log "3. weights: publish-to-received, 4 law-wire-check readers ($CPU_BYTES and $PAPER_BYTES bytes)"
read -r CPU_WIRE CPU_WIRE4 _ < <(bcast bcpu "$CPU_BYTES" 5 1)
read -r PAPER_WIRE PAPER_WIRE4 _ < <(bcast bpaper "$PAPER_BYTES" 5 3)
for v in "cpu_default $CPU_N" "paper $PAPER_N"; do
  [ "${v#* }" -gt 0 ] || { log "3. weights: no actor of the ${v% *} real path applied a version >= 1 (logs: $W/w*-actor?.log)"; exit 1; }
done
emit service_weights_cpu_default_bytes "$CPU_BYTES" bytes
emit service_weights_paper_bytes "$PAPER_BYTES" bytes
emit service_weights_cpu_default_applied_ms "$CPU_REAL" ms "$CPU_WIRE"
emit service_weights_cpu_default_applied_all4_ms "$CPU_REAL4" ms "$CPU_WIRE4"
emit service_weights_paper_applied_ms "$PAPER_REAL" ms "$PAPER_WIRE"
emit service_weights_paper_applied_all4_ms "$PAPER_REAL4" ms "$PAPER_WIRE4"
emit service_weights_cpu_default_received_ms "$CPU_WIRE" ms
emit service_weights_cpu_default_received_all4_ms "$CPU_WIRE4" ms
emit service_weights_paper_received_ms "$PAPER_WIRE" ms
emit service_weights_paper_received_all4_ms "$PAPER_WIRE4" ms
fi

# ---------------------------------------------------------------- 5. secure
# DDS Security's cost: the ingest and weights measurements above, each run with
# the plain loopback XML (the baseline) and then with the secure one
# (deploy/security/make-identities.sh: authentication, access control, AES-GCM
# payloads, signed submessages) in the same run. The functions above run
# unchanged: in secure mode BIN is a directory of wrappers that give each
# binary its identity (learner; actor-<id>; law-wire-check's readers and
# flooders an actor, its publishers the learner).
if want secure; then
SEC=$W/secure
REAL_BIN=$BIN
PLAIN_URI=$CYCLONEDDS_URI
log "5. secure: identities for runs bench_* in $SEC/ids/security"
deploy/security/make-identities.sh "$SEC/ids" --run 'bench_*' --actors 4 > "$W/secure-identities.log"
mkdir -p "$SEC/bin"
printf '#!/bin/sh\nLAW_DDS_IDENTITY=learner exec %s/law-learner "$@"\n' "$REAL_BIN" > "$SEC/bin/law-learner"
printf '#!/bin/sh\nid=0 prev=\nfor a in "$@"; do [ "$prev" = --actor-id ] && id=$a; prev=$a; done\nLAW_DDS_IDENTITY=actor-$id exec %s/law-actor "$@"\n' \
  "$REAL_BIN" > "$SEC/bin/law-actor"
# law-wire-check: the learner's identity to publish weights, else the actor's it floods as
# (an actor identity may publish only in its own partition).
printf '#!/bin/sh\nid=0 prev=\nfor a in "$@"; do [ "$prev" = --actor-id ] && id=$a; prev=$a; done\nid=actor-$id\ncase " $* " in *" bcast "*|*" publish-weights "*) id=learner ;; esac\nLAW_DDS_IDENTITY=$id exec %s/law-wire-check "$@"\n' \
  "$REAL_BIN" > "$SEC/bin/law-wire-check"
chmod +x "$SEC/bin"/*
mode() {  # mode plain|secure
  if [ "$1" = secure ]; then BIN=$SEC/bin CYCLONEDDS_URI="file://$SEC/ids/security/cyclonedds.xml"
  else BIN=$REAL_BIN CYCLONEDDS_URI=$PLAIN_URI; fi
  export CYCLONEDDS_URI
}
declare -A S_MBS S_RPS S_MBS4 S_CPU S_CPU4 S_PAPER S_PAPER4 S_REAL S_REAL4 S_LATE
for m in plain secure; do
  mode $m
  log "5. secure: ingest ($m), N = $N then 4N"
  start_learner learner-s$m "$SEC/ingest-$m"
  flood flood-s$m bench_learner_s$m "$SEC/ingest-$m" 1 "$N" --pre-encode
  flood flood-s$m-4n bench_learner_s$m "$SEC/ingest-$m" 2 $((4 * N))
  stop learner-s$m
  S_MBS[$m]=$(acked flood-s$m) S_RPS[$m]=$(acked_rps flood-s$m) S_MBS4[$m]=$(acked flood-s$m-4n)
  rm -f "$SEC/ingest-$m/trajectories.log"
done
S_BYTES=$(sed -n 's/.*published weights version 0 (\([0-9]*\) bytes.*/\1/p' "$W/learner-splain.log")
S_PAPER_BYTES=${PAPER_BYTES:-28378709}  # the weights section's figure when it ran, else the paper size measured there
for m in plain secure; do
  mode $m
  log "5. secure: weights to 4 readers ($m; $S_BYTES and $S_PAPER_BYTES bytes)"
  read -r S_CPU[$m] S_CPU4[$m] _ < <(bcast bs${m}cpu "$S_BYTES" 5 1)
  read -r S_PAPER[$m] S_PAPER4[$m] _ < <(bcast bs${m}paper "$S_PAPER_BYTES" 5 3)
  # A late joiner: discovery (and in secure mode the handshake) plus the transient-local sample.
  start late-pub-$m "$BIN/law-wire-check" --domain $D --run bench_late_$m publish-weights --bytes "$S_BYTES" --hold 30
  wait_for "$W/late-pub-$m.log" published 30 late-pub-$m
  sleep 1
  "$BIN/law-wire-check" --domain $D --run bench_late_$m read-weights --timeout 30 > "$W/late-read-$m.log" 2>&1
  stop late-pub-$m
  S_LATE[$m]=$(sed -n 's/.* verified after \([0-9.]*\) s.*/\1/p' "$W/late-read-$m.log")
  log "5. secure: the real path at the CPU default ($m; 4 actors, 2 tiny iterations)"
  weights_real ws$m configs/cpu_default.yaml 2
  read -r S_REAL[$m] S_REAL4[$m] _ < <(latency ws$m)
done
mode plain
emit service_secure_ingest_mb_per_s "${S_MBS[secure]}" MB/s "${S_MBS[plain]}"
emit service_secure_ingest_trajectories_per_s "${S_RPS[secure]}" trajectories/s "${S_RPS[plain]}"
emit service_secure_ingest_4n_mb_per_s "${S_MBS4[secure]}" MB/s "${S_MBS4[plain]}"
emit service_secure_weights_cpu_default_received_ms "${S_CPU[secure]}" ms "${S_CPU[plain]}"
emit service_secure_weights_cpu_default_received_all4_ms "${S_CPU4[secure]}" ms "${S_CPU4[plain]}"
emit service_secure_weights_paper_received_ms "${S_PAPER[secure]}" ms "${S_PAPER[plain]}"
emit service_secure_weights_paper_received_all4_ms "${S_PAPER4[secure]}" ms "${S_PAPER4[plain]}"
emit service_secure_weights_cpu_default_applied_ms "${S_REAL[secure]}" ms "${S_REAL[plain]}"
emit service_secure_weights_cpu_default_applied_all4_ms "${S_REAL4[secure]}" ms "${S_REAL4[plain]}"
emit service_secure_late_joiner_weights_s "${S_LATE[secure]}" s "${S_LATE[plain]}"
fi

# ---------------------------------------------------------------- 6. old
# This build against an earlier one (BENCH_OLD): the same ingest flood, the same
# 2-actor collection and the same real weights path, each run with either build's
# binaries and config in turn, BENCH_OLD_REPS rounds (4) interleaved, either
# build first in alternate rounds; medians, this build's figure as the value and
# the old one's as the baseline.
if want old; then
[ -x "$OLD/build/bin/law-learner" ] || { log "6. old: BENCH_OLD=$OLD has no build/bin/law-learner"; exit 1; }
NEW_BIN=$BIN NEW_CPU=("${CPU[@]}")
build_of() {  # build_of new|old
  if [ "$1" = old ]; then BIN=$OLD/build/bin CPU=(--config "$OLD/configs/cpu_default.yaml" --set "dataset.dir=$DATA")
  else BIN=$NEW_BIN CPU=("${NEW_CPU[@]}"); fi
}
REPS=${BENCH_OLD_REPS:-4}
declare -A O_ING O_COL O_W
for r in $(seq 1 "$REPS"); do
  order="new old"
  [ $((r % 2)) = 0 ] && order="old new"  # either build first in turn: no order bias
  for b in $order; do
    build_of $b
    start_learner learner-o$b$r "$W/old-ingest-$b$r"
    flood flood-o$b$r bench_learner_o$b$r "$W/old-ingest-$b$r" 1 "$N" --pre-encode
    stop learner-o$b$r
    rm -f "$W/old-ingest-$b$r/trajectories.log"
    O_ING[$b]+=" $(acked flood-o$b$r)"
    read -r sps _ _ < <(collect_run ocollect$b$r 2)
    O_COL[$b]+=" $sps"
    weights_real ow$b$r "${CPU[1]}" 2
    read -r lat _ _ _ < <(latency ow$b$r)
    O_W[$b]+=" $lat"
    log "6. old, round $r of $REPS ($b): ingest $(acked flood-o$b$r) MB/s, collection $sps steps/s, weights applied $lat ms"
  done
done
build_of new
# shellcheck disable=SC2086 # the lists are space-separated numbers
emit service_vs_old_ingest_mb_per_s "$(stat med ${O_ING[new]})" MB/s "$(stat med ${O_ING[old]})"
# shellcheck disable=SC2086
emit service_vs_old_collect_2actor_steps_per_s "$(stat med ${O_COL[new]})" steps/s "$(stat med ${O_COL[old]})"
# shellcheck disable=SC2086
emit service_vs_old_weights_cpu_default_applied_ms "$(stat med ${O_W[new]})" ms "$(stat med ${O_W[old]})"
fi

python3 -c "
import json; print(json.dumps([json.loads(l) for l in open('$RESULTS')], indent=2))" > "$OUT"
log "wrote $OUT ($(wc -l < "$RESULTS") figures; logs in $W)"
