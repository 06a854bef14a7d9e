#!/usr/bin/env bash
# Soak: one learner and N actors on loopback for M minutes, then a clean stop
# (actors first: they flush; then the learner), and the figures: RSS of every
# process (the median of the first window after warm-up against the last
# window: flat within 10%?), ingest throughput per window (steady?), and lost
# or doubled episodes (every episode an actor flushed is stored exactly once,
# each actor's seqs 0..max without a gap). Not part of the test suite.
#   scripts/soak.sh [--minutes 30] [--actors 4] [--run-dir runs/soak] [--window 5] [--set k=v ...]
# By default the schedule's first iteration never completes (update_size
# 10^9), so the soak is of collection, ingest and the store under a steady
# load; pass e.g. --set dagger.update_size=200 to soak training rounds too.
# The store grows by what the actors collect: ~80 MB/s with 4 actors at the
# CPU default's 64x64 images on 2 cores; --set policy.depth_size=16 --set
# policy.rgb_size=16 makes that ~16 MB/s.
# Writes RUN/soak.json and the plots of `law plot-run`; prints the figures.
set -euo pipefail
cd "$(dirname "$0")/.."
MINUTES=30 ACTORS=4 RUN_DIR=runs/soak WINDOW=5
SETS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --minutes) MINUTES="$2"; shift 2 ;;
    --actors) ACTORS="$2"; shift 2 ;;
    --run-dir) RUN_DIR="$2"; shift 2 ;;
    --window) WINDOW="$2"; shift 2 ;;
    --set) SETS+=(--set "$2"); shift 2 ;;
    -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
    *) echo "soak: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ -e "$RUN_DIR/run.json" ] && { echo "soak: $RUN_DIR already holds a run; remove it" >&2; exit 1; }
scripts/setup.sh > /dev/null
BIN=build/bin
export CYCLONEDDS_URI="${CYCLONEDDS_URI:-file://$PWD/deploy/cyclonedds/loopback.xml}"
DATASET="${DATASET:-runs/local/dataset}"
[ -e "$DATASET/train/train.json.gz" ] || $BIN/law dataset gen --out "$DATASET" --seed 0
RUN_NAME=soak_$$
DOMAIN=${SOAK_DOMAIN:-88}
mkdir -p "$RUN_DIR/logs"
COMMON=(--config configs/cpu_default.yaml --run-dir "$RUN_DIR" --run "$RUN_NAME" --domain "$DOMAIN"
        --set dataset.dir="$DATASET" --set dagger.update_size=1000000000 --set collect.envs=4
        --set collect.threads=1 "${SETS[@]}")
declare -A PID=()
cleanup() { for p in "${PID[@]}"; do kill -9 "$p" 2>/dev/null || true; done; }
trap cleanup EXIT
$BIN/law-learner "${COMMON[@]}" > "$RUN_DIR/logs/learner.log" 2>&1 &
PID[learner]=$!
for ((i = 0; i < ACTORS; i++)); do
  $BIN/law-actor "${COMMON[@]}" --actor-id $i > "$RUN_DIR/logs/actor-$i.log" 2>&1 &
  PID[actor$i]=$!
done
echo "soak: learner + $ACTORS actors for $MINUTES min in $RUN_DIR (watch: $BIN/law top --run $RUN_NAME --domain $DOMAIN)"
END=$(($(date +%s) + MINUTES * 60))
while [ "$(date +%s)" -lt $END ]; do
  for name in "${!PID[@]}"; do
    kill -0 "${PID[$name]}" 2>/dev/null || { echo "soak: $name died (see $RUN_DIR/logs/)" >&2; exit 1; }
  done
  left=$((END - $(date +%s)))
  printf '\rsoak: %d min %02d s left, %s stored ' $((left / 60)) $((left % 60)) \
    "$(tail -n 1 "$RUN_DIR/metrics/learner.jsonl" 2>/dev/null | python3 -c 'import json,sys; print(json.loads(sys.stdin.read() or "{}").get("stored", 0))' 2>/dev/null || echo 0)"
  sleep 10
done
echo
echo "soak: stopping the actors (they flush), then the learner"
for ((i = 0; i < ACTORS; i++)); do kill -TERM "${PID[actor$i]}"; done
for ((i = 0; i < ACTORS; i++)); do
  rc=0; timeout 120 tail --pid="${PID[actor$i]}" -f /dev/null || rc=$?
  wait "${PID[actor$i]}" || rc=$?
  [ $rc -eq 0 ] || echo "soak: actor $i exited with $rc" >&2
  unset "PID[actor$i]"
done
kill -TERM "${PID[learner]}"; wait "${PID[learner]}" || true
unset "PID[learner]"
$BIN/law store list --run-dir "$RUN_DIR" > "$RUN_DIR/store-list.txt"
python3 - "$RUN_DIR" "$ACTORS" "$WINDOW" <<'EOF'
import glob, json, os, re, statistics, sys, collections
run, actors, window = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]) * 60
def lines(path): return [json.loads(l) for l in open(path) if l.strip()]
L = lines(f"{run}/metrics/learner.jsonl")
t0 = next(x["t"] for x in L if x.get("stored", 0) > 0)  # first stored episode: warm-up over
t1 = L[-1]["t"]
def windows(rows, key):
    out = []
    t = t0 + 60  # one more minute of warm-up
    while t + window <= t1 + 1:
        v = [x[key] for x in rows if t <= x["t"] < t + window and key in x]
        if v: out.append(statistics.median(v) if key == "rss_mb" else sum(v) / len(v))
        t += window
    return out
res = {"minutes": (t1 - t0) / 60, "window_minutes": window / 60, "processes": {}}
procs = {"learner": L}
for a in range(actors): procs[f"actor-{a}"] = lines(f"{run}/metrics/actor-{a}.jsonl")
flat = True
for name, rows in procs.items():
    w = windows(rows, "rss_mb")
    ratio = w[-1] / w[0] if len(w) >= 2 else float("nan")
    flat &= abs(ratio - 1) <= 0.10
    res["processes"][name] = {"rss_mb_first": w[0] if w else None, "rss_mb_last": w[-1] if w else None,
                              "rss_ratio": ratio, "rss_mb_max": max(x["rss_mb"] for x in rows)}
thr = windows(L, "ingest_steps_per_s")
res["ingest_steps_per_s_windows"] = thr
res["throughput_min_over_max"] = min(thr) / max(thr) if thr else float("nan")
res["rss_flat_within_10pct"] = flat
flushed = {}
for a in range(actors):
    m = re.findall(r"every trajectory is durable \((\d+) episodes", open(f"{run}/logs/actor-{a}.log").read())
    flushed[a] = int(m[-1]) if m else -1
seqs = collections.defaultdict(list)
for l in open(f"{run}/store-list.txt"):
    if l.startswith("#"): continue
    f = l.split(); seqs[int(f[2])].append(int(f[4]))
res["flushed"] = flushed
res["stored"] = {a: len(seqs[a]) for a in range(actors)}
res["duplicates"] = sum(len(s) - len(set(s)) for s in seqs.values())
res["gaps"] = sum(max(s) + 1 - len(set(s)) for s in seqs.values() if s)
res["lost"] = sum(max(0, flushed[a] - len(set(seqs[a]))) for a in range(actors))
json.dump(res, open(f"{run}/soak.json", "w"), indent=1)
print(f"soak: {res['minutes']:.1f} min after warm-up, windows of {window / 60:.0f} min")
for name, p in res["processes"].items():
    if p["rss_mb_first"] is None:
        print(f"  {name:10s} RSS: no whole window after warm-up (run longer)"); continue
    print(f"  {name:10s} RSS {p['rss_mb_first']:.0f} -> {p['rss_mb_last']:.0f} MiB (x{p['rss_ratio']:.3f}, max {p['rss_mb_max']:.0f})")
print("  ingest steps/s per window: " + " ".join(f"{v:.0f}" for v in thr) +
      f" (min/max {res['throughput_min_over_max']:.2f})")
print(f"  episodes: flushed {sum(flushed.values())}, stored {sum(res['stored'].values())}, "
      f"lost {res['lost']}, duplicates {res['duplicates']}, seq gaps {res['gaps']}")
print(f"  RSS flat within 10%: {flat}")
EOF
scripts/plot-run "$RUN_DIR" > /dev/null 2>&1 || echo "soak: plots not written" >&2
echo "soak: figures in $RUN_DIR/soak.json, plots in $RUN_DIR/plots/"
