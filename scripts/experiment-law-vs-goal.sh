#!/usr/bin/env bash
# The paper's comparison, through the service: CMA agents trained with goal and
# LAW pano supervision (and the #N ablation: LAW step, #2, #4) with identical
# settings, several seeds, each run a law-learner and law-actors over DDS
# (deploy/run-local.sh); every checkpoint evaluated on val_seen and val_unseen;
# then `law experiment-report` writes the report and its pictures from the files.
#
#   scripts/experiment-law-vs-goal.sh [--preset smoke|hour|paper] [--seeds N] [--parts LIST]
#                                     [--out DIR] [--actors N] [--report FILE] [--images DIR]
#
# --preset   smoke: the pipeline in minutes (its test; numbers mean nothing).
#            hour (default): 3 seeds of goal and LAW pano on the benchmark dataset in
#            about an hour on 2 cores; with the ablation and the R2R-like dataset
#            (one seed each) about two hours in all.
#            paper: the paper's model sizes and VLN-CE's schedule (configs/paper.yaml,
#            10 iterations of 5,000 episodes) for bigger machines.
# --seeds    seeds of goal and LAW pano (the ablation and R2R-like runs use seed 1)
# --parts    comma-separated: main (goal, LAW pano x seeds), ablation (law-step, law-2,
#            law-4 on the benchmark dataset), r2r-like (goal and LAW pano on the R2R-like
#            dataset); default main,ablation,r2r-like (smoke: main)
# --out      the experiment directory (default runs/experiments/law-vs-goal-PRESET)
# --report   where the report goes (default docs/RESULTS.md; smoke: OUT/RESULTS.md),
#            pictures in --images (default beside it in images/results/)
#
# Everything stays under OUT: the datasets, each run's directory (checkpoints,
# metrics, logs), every evaluation's per-episode results, and summary.json that
# names them. Interrupted, it continues where it stopped when run again with
# the same arguments (finished steps are skipped, an unfinished run resumes from
# its checkpoint). LAW_NO_SETUP=1 skips scripts/setup.sh.
set -euo pipefail
cd "$(dirname "$0")/.."

ARGS="$*"
PRESET=hour
SEEDS=""
PARTS=""
OUT=""
ACTORS=2
REPORT=""
IMAGES=""
while [ $# -gt 0 ]; do
  case "$1" in
    --preset) PRESET="$2"; shift 2 ;;
    --seeds) SEEDS="$2"; shift 2 ;;
    --parts) PARTS="$2"; shift 2 ;;
    --out) OUT="$2"; shift 2 ;;
    --actors) ACTORS="$2"; shift 2 ;;
    --report) REPORT="$2"; shift 2 ;;
    --images) IMAGES="$2"; shift 2 ;;
    -h|--help) sed -n '2,30p' "$0"; exit 0 ;;
    *) echo "experiment: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done

# Per preset: the training config, the dataset sizes (law dataset gen flags)
# and the default seeds. hour: val_seen 200 and val_unseen 160 episodes, as many
# as an hour allows (each run evaluates 3 checkpoints on both, ~2/3 of its time);
# paired over 5 seeds that resolves SR differences of about +-0.035 (README).
case "$PRESET" in
  smoke)
    CONFIG=configs/experiment/smoke.yaml
    GEN=(--houses 2 --val-unseen-houses 1 --episodes-per-house 8 --val-episodes-per-house 6 --two-floor-every 0)
    : "${SEEDS:=2}" "${PARTS:=main}" ;;
  hour)
    CONFIG=configs/experiment/hour.yaml
    GEN=(--houses 10 --val-unseen-houses 8 --episodes-per-house 50 --val-episodes-per-house 20)
    : "${SEEDS:=3}" "${PARTS:=main,ablation,r2r-like}" ;;
  paper)
    CONFIG=configs/paper.yaml
    GEN=(--houses 60 --val-unseen-houses 11 --episodes-per-house 180 --val-episodes-per-house 30)
    : "${SEEDS:=3}" "${PARTS:=main,ablation,r2r-like}" ;;
  *) echo "experiment: --preset expects smoke, hour or paper, got '$PRESET'" >&2; exit 2 ;;
esac
[[ "$SEEDS" =~ ^[1-9][0-9]*$ ]] || { echo "experiment: --seeds needs a positive number, got '$SEEDS'" >&2; exit 2; }
[[ "$ACTORS" =~ ^[1-9][0-9]*$ ]] || { echo "experiment: --actors needs a positive number, got '$ACTORS'" >&2; exit 2; }
for p in ${PARTS//,/ }; do
  case "$p" in main|ablation|r2r-like) ;; *) echo "experiment: unknown part '$p' in --parts (main, ablation, r2r-like)" >&2; exit 2 ;; esac
done
has_part() { [[ ",$PARTS," == *",$1,"* ]]; }
OUT="${OUT:-runs/experiments/law-vs-goal-$PRESET}"
if [ -z "$REPORT" ]; then
  if [ "$PRESET" = smoke ]; then REPORT="$OUT/RESULTS.md"; else REPORT=docs/RESULTS.md; fi
fi
IMAGES="${IMAGES:-$(dirname "$REPORT")/images/results}"

[ "${LAW_NO_SETUP:-0}" = 1 ] || scripts/setup.sh
export LAW_NO_SETUP=1
BIN=build/bin
mkdir -p "$OUT"
# One config for the whole experiment: a second call must not mix settings
# (comments aside).
settings() { grep -v -e '^[[:space:]]*#' -e '^[[:space:]]*$' "$1"; }
if [ -e "$OUT/config.yaml" ]; then
  cmp -s <(settings "$CONFIG") <(settings "$OUT/config.yaml") || {
    echo "experiment: $OUT was started with another config ($OUT/config.yaml differs from $CONFIG); use another --out" >&2
    exit 1
  }
else
  cp "$CONFIG" "$OUT/config.yaml"
fi
ITERATIONS=$(sed -n 's/.*iterations: *\([0-9]*\).*/\1/p' "$OUT/config.yaml" | head -n 1)
[ -n "$ITERATIONS" ] || { echo "experiment: $OUT/config.yaml names no dagger iterations" >&2; exit 1; }
T0=$(date +%s)
[ -s "$OUT/started" ] || date -u +%Y-%m-%dT%H:%M:%SZ > "$OUT/started"  # the first call's start
STARTED=$(cat "$OUT/started")
log() { printf '[experiment %s, %s] %s\n' "$PRESET" "$(date -u -d @$(($(date +%s) - T0)) +%H:%M:%S)" "$*"; }

# ---- datasets: generated once, with their statistics and the oracles as agents
dataset() {  # dataset NAME PRESET
  local name="$1" preset="$2" dir="$OUT/datasets/$1"
  if [ ! -e "$dir/generation.json" ]; then
    log "dataset $name: law dataset gen --preset $preset ${GEN[*]}"
    rm -rf "$dir"
    $BIN/law dataset gen --out "$dir" --preset "$preset" --seed 0 "${GEN[@]}"
  fi
  for split in train val_seen val_unseen; do
    [ -s "$dir/stats-$split.json" ] && continue
    $BIN/law dataset stats --episodes "$dir/$split/$split.json.gz" --gt "$dir/$split/${split}_gt.json.gz" \
      --scenes "$dir/scenes" --json 2> /dev/null > "$dir/stats-$split.json.tmp"
    mv "$dir/stats-$split.json.tmp" "$dir/stats-$split.json"
  done
  for oracle in goal law-pano law-step; do
    for split in val_seen val_unseen; do
      local f="$dir/oracle-$oracle-$split.json"
      [ -s "$f" ] || $BIN/law eval-oracle --dataset "$dir" --split $split --oracle $oracle --out "$f" > /dev/null
    done
  done
}

# ---- runs: the service (learner + actors), then every checkpoint evaluated
RUNS=()
for s in $(seq 1 "$SEEDS"); do
  has_part main && RUNS+=("benchmark goal $s" "benchmark law-pano $s")
done
if has_part ablation; then RUNS+=("benchmark law-step 1" "benchmark law-2 1" "benchmark law-4 1"); fi
if has_part r2r-like; then RUNS+=("r2r-like goal 1" "r2r-like law-pano 1"); fi

train_and_eval() {  # train_and_eval DATASET SUPERVISION SEED
  local ds="$1" sup="$2" seed="$3"
  local name="$ds-$sup-s$seed" dir="$OUT/runs/$ds-$sup-s$seed"
  local last
  last=$(printf '%s/checkpoints/ckpt-%06d.law' "$dir" "$ITERATIONS")
  if [ ! -e "$last" ]; then
    local resume=()
    [ -e "$dir/run.json" ] && resume=(--resume)
    mkdir -p "$dir"
    local t=$(date +%s)
    DATASET="$OUT/datasets/$ds" deploy/run-local.sh --run-dir "$dir" --config "$OUT/config.yaml" --actors "$ACTORS" \
      --no-eval "${resume[@]}" --set seed="$seed" --set dagger.supervision="$sup" \
      --set checkpoints.keep=$((ITERATIONS + 1)) > "$OUT/runs/$name.log" 2>&1 || {
      echo "experiment: run $name failed (see $OUT/runs/$name.log; run the script again to resume it)" >&2
      tail -n 20 "$OUT/runs/$name.log" >&2
      exit 1
    }
    echo $(($(date +%s) - t + $(cat "$dir/train_wall_s" 2> /dev/null || echo 0))) > "$dir/train_wall_s"
  fi
  for ckpt in "$dir"/checkpoints/ckpt-*.law; do
    local it
    it=$(basename "$ckpt" .law)
    for split in val_seen val_unseen; do
      local f="$dir/eval/$it/$split.json"
      [ -s "$f" ] && continue
      mkdir -p "$dir/eval/$it"
      $BIN/law eval --checkpoint "$ckpt" --dataset "$OUT/datasets/$ds" --split $split --out "$f" \
        > "$dir/eval/$it/$split.log" 2>&1 || {
        echo "experiment: law eval of $ckpt on $split failed (see $dir/eval/$it/$split.log):" >&2
        tail -n 5 "$dir/eval/$it/$split.log" >&2
        exit 1
      }
    done
  done
}

dataset benchmark benchmark
has_part r2r-like && dataset r2r-like r2r-like
n=${#RUNS[@]}
worked=0 worked_s=0  # runs this call trained or evaluated, and their time (for the ETA)
for i in "${!RUNS[@]}"; do
  read -r ds sup seed <<< "${RUNS[$i]}"
  t_run=$(date +%s)
  train_and_eval "$ds" "$sup" "$seed"
  took=$(($(date +%s) - t_run))
  [ $took -gt 2 ] && worked=$((worked + 1)) worked_s=$((worked_s + took))
  eta=""
  [ $worked -gt 0 ] && eta=", ETA $((worked_s * (n - i - 1) / worked)) s"
  log "run $((i + 1))/$n $ds $sup seed $seed: $took s; elapsed $(($(date +%s) - T0)) s$eta"
done
WALL=$(($(date +%s) - T0 + $(cat "$OUT/wall_s" 2> /dev/null || echo 0)))
echo "$WALL" > "$OUT/wall_s"

# ---- summary.json: what was run and where every file is
COMMIT="$(git rev-parse --short HEAD 2> /dev/null || echo unknown)$(git diff --quiet HEAD 2> /dev/null || echo ' (with local changes)')"
python3 - "$OUT" "$PRESET" "$COMMIT" "$STARTED" "$WALL" "$ARGS" "${GEN[*]}" "${RUNS[@]}" <<'PY'
import json, os, sys, glob, platform
out, preset, commit, started, wall, args, gen = sys.argv[1:8]
runs = [r.split() for r in sys.argv[8:]]
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), platform.machine())
summary = {
    "experiment": "law-vs-goal", "preset": preset, "commit": commit, "started": started, "wall_s": float(wall),
    "host": {"cores": os.cpu_count(), "cpu": cpu},
    "commands": [("scripts/experiment-law-vs-goal.sh " + args).strip()],
    "config": "config.yaml", "datasets": [], "runs": []}
for name in sorted({r[0] for r in runs}):
    d = f"datasets/{name}"
    gen_json = json.load(open(os.path.join(out, d, "generation.json")))
    summary["datasets"].append({
        "name": name, "dir": d, "r2r_like": gen_json["preset"] == "r2r-like",
        "gen_command": f"law dataset gen --out {d} --preset {gen_json['preset']} --seed 0 {gen}",
        "description": gen_json["preset"] + " preset (" + json.dumps(gen_json["generator"]) + ")",
        "generation": f"{d}/generation.json",
        "stats": {s: f"{d}/stats-{s}.json" for s in ("train", "val_seen", "val_unseen")},
        "oracles": [{"oracle": o, "split": s, "results": f"{d}/oracle-{o}-{s}.json"}
                    for o in ("goal", "law-pano", "law-step") for s in ("val_seen", "val_unseen")]})
for ds, sup, seed in runs:
    rd = f"runs/{ds}-{sup}-s{seed}"
    evals = []
    for f in sorted(glob.glob(os.path.join(out, rd, "eval", "ckpt-*", "*.json"))):
        it = os.path.basename(os.path.dirname(f))
        evals.append({"checkpoint": f"{rd}/checkpoints/{it}.law", "iteration": int(it.split("-")[1]),
                      "split": os.path.basename(f)[:-5], "results": os.path.relpath(f, out)})
    wall_f = os.path.join(out, rd, "train_wall_s")
    summary["runs"].append({
        "name": f"{ds}/{sup}/seed{seed}", "dataset": ds, "supervision": sup, "seed": int(seed), "run_dir": rd,
        "wall_s": float(open(wall_f).read()) if os.path.exists(wall_f) else None,
        "metrics": f"{rd}/metrics/learner.jsonl", "evals": evals})
tmp = os.path.join(out, "summary.json.tmp")
json.dump(summary, open(tmp, "w"), indent=1)
os.replace(tmp, os.path.join(out, "summary.json"))
PY
log "wrote $OUT/summary.json ($n runs, ${WALL} s)"
mkdir -p "$IMAGES"
$BIN/law experiment-report --summary "$OUT/summary.json" --out "$REPORT" --images "$IMAGES" \
  --image-prefix "$(python3 -c 'import os,sys; print(os.path.relpath(sys.argv[1], os.path.dirname(sys.argv[2]) or "."))' "$IMAGES" "$REPORT")"
log "wrote $REPORT and its pictures in $IMAGES"
