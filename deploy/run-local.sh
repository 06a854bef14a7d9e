#!/usr/bin/env bash
# The main job: the distributed DAgger service on this machine. One law-learner
# and N law-actors talk over Cyclone DDS on loopback (deploy/cyclonedds/
# loopback.xml unless CYCLONEDDS_URI is set). By default it trains, through the
# service, an agent that navigates: the default preset's recipe
# (configs/experiment/wide-stop.yaml; docs/RECIPE.md) on the benchmark dataset
# (generated if missing) with its visual encoders pretrained once and frozen,
# LAW-pano supervision, teacher forcing then 5 DAgger iterations (~4 min on 2
# cores), then chooses the checkpoint on val_seen's first 800 episodes and
# evaluates it on val_unseen. It restarts an actor that dies, stops everything
# cleanly on Ctrl-C (resume with --resume), and plots the run.
#
#   deploy/run-local.sh [--quick] [--actors N] [--run-dir DIR] [--run NAME] [--config FILE] [--resume]
#                       [--eval-actor] [--secure] [--no-eval] [--set key=value ...]
#
# --quick: the pipeline check instead (~1 min): the CPU default config on a small
# generated dataset for two tiny iterations (ITERATIONS, UPDATE_SIZE, EPOCHS, ENVS
# override them), the last checkpoint evaluated; it does not train a useful agent.
# --run: the run's name, which prefixes its DDS topics (default: DIR's last part;
# two runs of one name on one DDS domain would talk to each other's processes).
# --config: another training config, used as it is with --set on top (DATASET
# names its dataset). --no-eval: skip the final evaluation. LAW_NO_SETUP=1 skips
# scripts/setup.sh (already built); LAW_DOMAIN=N puts the run on DDS domain N.
#
# --secure: DDS Security (authentication, access control, encryption): creates the
# run's CA and identities in DIR/security/ if missing (deploy/security/
# make-identities.sh) and runs every process with DIR/security/cyclonedds.xml
# under its own identity (learner, actor-<id>).
# Watch it with `build/bin/law top --run NAME` (NAME and, with --secure, the
# environment it needs are printed at the start).
set -euo pipefail
cd "$(dirname "$0")/.."

ACTORS=2
RUN_DIR=runs/local/service
RUN_NAME=""
RESUME=()
EVAL_ACTOR=0
SECURE=0
CONFIG=""
QUICK=0
FINAL_EVAL=1
SETS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) QUICK=1; shift ;;
    --actors) ACTORS="$2"; shift 2 ;;
    --run-dir) RUN_DIR="$2"; shift 2 ;;
    --run) RUN_NAME="$2"; shift 2 ;;
    --resume) RESUME=(--resume); shift ;;
    --eval-actor) EVAL_ACTOR=1; shift ;;
    --secure) SECURE=1; shift ;;
    --config) CONFIG="$2"; shift 2 ;;
    --no-eval) FINAL_EVAL=0; shift ;;
    --set) SETS+=(--set "$2"); shift 2 ;;
    -h|--help) sed -n '2,30p' "$0"; exit 0 ;;
    *) echo "run-local: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[[ "$ACTORS" =~ ^[1-9][0-9]*$ ]] || { echo "run-local: --actors needs a positive number, got '$ACTORS'" >&2; exit 2; }

[ "${LAW_NO_SETUP:-0}" = 1 ] || scripts/setup.sh
BIN=build/bin
export CYCLONEDDS_URI="${CYCLONEDDS_URI:-file://$PWD/deploy/cyclonedds/loopback.xml}"
RECIPE=0
[ -z "$CONFIG" ] && [ $QUICK -eq 0 ] && RECIPE=1
# Steps: the dataset, the run, the evaluation; the recipe adds the encoders and the checkpoint's choice.
STEPS=$((2 + FINAL_EVAL + RECIPE * (1 + FINAL_EVAL)))
step=0
banner() { step=$((step + 1)); echo "run-local: [$step/$STEPS] $*"; }
if [ $RECIPE -eq 1 ]; then
  # The default preset's dataset and encoders, as scripts/experiment-law-vs-goal.sh makes them.
  DATASET="${DATASET:-runs/local/benchmark}"
  banner "dataset $DATASET"
  [ -e "$DATASET/train/train.json.gz" ] || $BIN/law dataset gen --out "$DATASET" --preset benchmark --seed 0 \
    --houses 80 --val-unseen-houses 20 --episodes-per-house 50 --val-episodes-per-house 20
  banner "visual encoders, pretrained on the training views and frozen ($DATASET/encoders.law)"
  [ -s "$DATASET/encoders.law" ] || {
    $BIN/law pretrain-encoders --config configs/experiment/wide-stop.yaml --set dataset.dir="$DATASET" \
      --frames 20000 --epochs 8 --out "$DATASET/encoders.law"  # written atomically
  }
else
  DATASET="${DATASET:-runs/local/dataset}"
  banner "dataset $DATASET"
  [ -e "$DATASET/train/train.json.gz" ] || $BIN/law dataset gen --out "$DATASET" --seed "${SEED:-0}"
fi
if [ ${#RESUME[@]} -eq 0 ] && [ -e "$RUN_DIR/run.json" ]; then
  echo "run-local: $RUN_DIR already holds a run: continue it with --resume, or remove it" >&2
  exit 1
fi
RUN_NAME=${RUN_NAME:-$(basename "$RUN_DIR" | tr -c 'A-Za-z0-9_\n' '_')}
LOGS="$RUN_DIR/logs"
mkdir -p "$LOGS"
TOP="$BIN/law top --run $RUN_NAME"
if [ $SECURE -eq 1 ]; then
  SEC="$(cd "$RUN_DIR" && pwd)/security"
  need=(learner monitor actor-100)
  for ((i = 0; i < ACTORS; i++)); do need+=(actor-$i); done
  for id in "${need[@]}"; do
    if [ ! -s "$SEC/$id/cert.pem" ] || [ ! -s "$SEC/cyclonedds.xml" ]; then
      deploy/security/make-identities.sh "$RUN_DIR" --run "$RUN_NAME" --actors "$ACTORS" --actor-ids 100
      break
    fi
  done
  export CYCLONEDDS_URI="file://$SEC/cyclonedds.xml"
  TOP="CYCLONEDDS_URI=$CYCLONEDDS_URI LAW_DDS_IDENTITY=monitor $TOP"
fi
if [ $RECIPE -eq 1 ]; then
  CONFIG=configs/experiment/wide-stop.yaml
  COMMON=(--set dataset.dir="$DATASET" --set policy.encoders="$(cd "$DATASET" && pwd)/encoders.law"
          --set policy.freeze_encoders=true "${SETS[@]}")
elif [ -z "$CONFIG" ]; then
  # The CPU default with a schedule sized for a minute on two cores: each
  # actor runs 4 simulators on one thread; 60 new episodes per iteration.
  CONFIG=configs/cpu_default.yaml
  COMMON=(--set dataset.dir="$DATASET" --set dagger.iterations="${ITERATIONS:-2}"
          --set dagger.update_size="${UPDATE_SIZE:-60}" --set dagger.epochs="${EPOCHS:-2}"
          --set collect.envs="${ENVS:-4}" --set collect.threads=1 "${SETS[@]}")
else
  [ -r "$CONFIG" ] || { echo "run-local: --config '$CONFIG' is not a readable file" >&2; exit 2; }
  COMMON=(--set dataset.dir="$DATASET" "${SETS[@]}")
fi
[ -n "${LAW_DOMAIN:-}" ] && COMMON=(--domain "$LAW_DOMAIN" "${COMMON[@]}")

declare -A PID=()
stop_all() {
  trap - INT TERM
  echo "run-local: stopping (the run can be continued with --resume)"
  for p in "${PID[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${PID[@]}"; do wait "$p" 2>/dev/null || true; done
  exit 130
}
trap stop_all INT TERM

start_actor() {
  LAW_DDS_IDENTITY=actor-$1 $BIN/law-actor --config "$CONFIG" --run-dir "$RUN_DIR" --run "$RUN_NAME" --actor-id "$1" "${COMMON[@]}" \
    >> "$LOGS/actor-$1.log" 2>&1 &
  PID[actor$1]=$!
}

banner "training: run '$RUN_NAME' in $RUN_DIR: 1 learner, $ACTORS actors$([ $SECURE -eq 1 ] && echo ", DDS Security") (logs in $LOGS/; watch: $TOP)"
# Each process's DDS identity (read by the secure XML only).
LAW_DDS_IDENTITY=learner $BIN/law-learner --config "$CONFIG" --run-dir "$RUN_DIR" --run "$RUN_NAME" "${RESUME[@]}" "${COMMON[@]}" \
  > >(tee -a "$LOGS/learner.log") 2>&1 &
PID[learner]=$!
for ((i = 0; i < ACTORS; i++)); do start_actor $i; done
if [ $EVAL_ACTOR -eq 1 ]; then
  LAW_DDS_IDENTITY=actor-100 $BIN/law-actor --config "$CONFIG" --run-dir "$RUN_DIR" --run "$RUN_NAME" --actor-id 100 --eval val_seen \
    --eval-episodes 20 "${COMMON[@]}" >> "$LOGS/eval-100.log" 2>&1 &
  PID[eval]=$!
fi

# Supervise: an actor that dies (not one the learner stopped) is restarted.
while kill -0 "${PID[learner]}" 2>/dev/null; do
  for ((i = 0; i < ACTORS; i++)); do
    p="${PID[actor$i]:-}"
    [ -n "$p" ] || continue
    if ! kill -0 "$p" 2>/dev/null; then
      rc=0; wait "$p" || rc=$?
      if [ $rc -ne 0 ]; then
        echo "run-local: actor $i exited with code $rc: restarting it (see $LOGS/actor-$i.log)"
        start_actor $i
      else
        unset "PID[actor$i]"
      fi
    fi
  done
  sleep 1
done
rc=0; wait "${PID[learner]}" || rc=$?
unset "PID[learner]"
for p in "${PID[@]}"; do wait "$p" 2>/dev/null || true; done
trap - INT TERM
if [ $rc -ne 0 ]; then
  echo "run-local: the learner exited with code $rc (see $LOGS/learner.log); continue with --resume" >&2
  exit $rc
fi

$BIN/law store stats --run-dir "$RUN_DIR"
scripts/plot-run "$RUN_DIR"
if [ $FINAL_EVAL -eq 1 ]; then
  CKPT=$(ls "$RUN_DIR/checkpoints"/ckpt-*.law | tail -1)
  if [ $RECIPE -eq 1 ]; then
    banner "the checkpoint, chosen on val_seen's first 800 episodes (never on val_unseen)"
    $BIN/law select-checkpoint --run-dir "$RUN_DIR" --dataset "$DATASET" --split val_seen --first 800 \
      --selected "$RUN_DIR/selected_iteration" 2> /dev/null
    CKPT=$(printf '%s/checkpoints/ckpt-%06d.law' "$RUN_DIR" "$(cat "$RUN_DIR/selected_iteration")")
  fi
  banner "evaluating $(basename "$CKPT") on val_unseen"
  $BIN/law eval --checkpoint "$CKPT" --dataset "$DATASET" --split val_unseen --out "$RUN_DIR/results_val_unseen.json" \
    --render 3 --render-dir "$RUN_DIR/eval_maps"
  echo "run-local: done; metrics in $RUN_DIR/metrics/, plots in $RUN_DIR/plots/, evaluation in $RUN_DIR/results_val_unseen.json"
else
  echo "run-local: done; metrics in $RUN_DIR/metrics/, plots in $RUN_DIR/plots/"
fi
