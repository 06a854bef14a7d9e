#!/usr/bin/env bash
# The paper's comparison, through the service: CMA agents trained with goal and
# LAW pano supervision (and the #N ablation: LAW step, #2, #4) with identical
# settings, several seeds, each run a law-learner and law-actors over DDS
# (deploy/run-local.sh). Each dataset's visual encoders are pretrained once
# (law pretrain-encoders) and loaded frozen by every run on it. Every checkpoint
# of a run is evaluated on the first SELECT episodes of val_seen; the best of
# them (SR, then nDTW, then the later) is the run's checkpoint, evaluated on
# the whole of val_seen and val_unseen (val_unseen never chooses anything).
# Then `law experiment-report` writes the report and its pictures from the files.
#
#   scripts/experiment-law-vs-goal.sh [--preset wide-stop|wide-stop-la|wide|four-hour|hour|paper|smoke] [--seeds N|A-B] [--parts LIST]
#                                     [--ablation-seeds N|A-B] [--preregistration FILE]
#                                     [--out DIR] [--actors N] [--report FILE] [--images DIR] [--pack DIR [--merge]]
#
# --preset   one of configs/experiment/presets.yaml (each preset's config, dataset
#            sizes, pretraining, selection and default seeds, parts and pack):
#            smoke: the pipeline in minutes (its test; numbers mean nothing).
#            wide-stop (default): 3 seeds of goal, LAW pano, the ablation and the
#            R2R-like pair (21 runs) on 80 + 20 houses, ~4 h on 2 cores: a
#            teacher-forcing phase, 5 DAgger iterations, GRUs of 128, the oracles'
#            STOP radius at 1.5 m instead of 0.5 m (configs/experiment/wide-stop.yaml;
#            docs/RECIPE.md rounds 4-7); checkpoints chosen on 800 val_seen episodes.
#            wide-stop-la: wide-stop with LAW's candidates beyond 1.0 m instead of
#            LAW's 0.5 m (configs/experiment/wide-stop-la.yaml; docs/RECIPE.md, "Why LAW
#            step's agents stop less").
#            wide: wide-stop at the 0.5 m radius (configs/experiment/wide.yaml).
#            four-hour: the same data with GRUs of 64 and 3 DAgger iterations
#            (configs/experiment/four-hour.yaml), 6-7 min a run, 2.7 h for the 21.
#            hour: the earlier, smaller recipe (10 houses; 3 DAgger iterations of 150).
#            paper: the paper's model sizes and VLN-CE's schedule (configs/paper.yaml,
#            10 iterations of 5,000 episodes) for bigger machines.
# --seeds    N: seeds 1..N of every supervision on every dataset; A-B: seeds A..B
#            (more seeds in a later call, into its own --out, merged with --merge)
# --ablation-seeds  the ablation's seeds (default: --seeds)
# --preregistration FILE: a pre-registered experiment (docs/PREREGISTRATION.md): the
#            benchmark dataset gets the test split FILE names (law dataset gen
#            --test-only), and every run's checkpoint chosen on val_seen is
#            evaluated on it too. FILE must be committed, unchanged, and name this
#            config and these seeds; the script refuses otherwise. Every test-split
#            evaluation is a look, appended to OUT/test_looks.jsonl before it runs
#            (which run, checkpoint, when, why, commit), packed and counted by the report.
# --pack     also write the compact per-episode results and everything the report
#            reads into DIR (default docs/results/PRESET, and docs/results/preregistered for a
#            pre-registered experiment; the committed ones are there), so that
#            `law experiment-report --summary DIR/summary.json` regenerates the report
#            without the runs or the datasets
# --merge    with --pack: keep what DIR holds of the same preset and config from other
#            calls (other --parts, run in another --out or on another machine), so
#            that one pack and report cover parts run separately; this call's runs
#            replace the pack's runs of the same name
# --parts    comma-separated: main (goal, LAW pano x seeds), ablation (law-step, law-2,
#            law-4 on the benchmark dataset), r2r-like (goal and LAW pano on the R2R-like
#            dataset); default main,ablation,r2r-like (smoke: main)
# --out      the experiment directory (default runs/experiments/law-vs-goal-PRESET)
# --report   where the report goes (default: the pack's RESULTS.md, docs/results/PRESET/RESULTS.md,
#            a history report; a pre-registered experiment's is docs/RESULTS.md, the
#            project's result; smoke: OUT/RESULTS.md), pictures in --images (default
#            images/ beside the report; docs/images/results for docs/RESULTS.md)
#
# Everything stays under OUT: the datasets, each run's directory (checkpoints,
# metrics, logs), every evaluation's per-episode results, and summary.json that
# names them. Interrupted, it continues where it stopped when run again with
# the same arguments (finished steps are skipped, an unfinished run resumes from
# its checkpoint). LAW_NO_SETUP=1 skips scripts/setup.sh.
#
# Why bash: every step here is a process the script starts, logs, times and skips
# or resumes by the files it leaves, which is what a shell says most directly;
# everything with types or rules (the presets, the checkpoint choice, summary.json,
# the pack, the report) is a `law` subcommand of the experiment engine
# (tools/experiment*.h, unit-tested in tests/tools/experiment_test.cc).
set -euo pipefail
cd "$(dirname "$0")/.."

ARGS="$*"
PRESET=wide-stop
PACK=""

SEEDS=""
ABLATION_SEEDS=""
PREREG=""
PARTS=""
OUT=""
ACTORS=2
MERGE=0
REPORT=""
IMAGES=""
while [ $# -gt 0 ]; do
  case "$1" in
    --preset) PRESET="$2"; shift 2 ;;
    --seeds) SEEDS="$2"; shift 2 ;;
    --ablation-seeds) ABLATION_SEEDS="$2"; shift 2 ;;
    --preregistration) PREREG="$2"; shift 2 ;;
    --parts) PARTS="$2"; shift 2 ;;
    --out) OUT="$2"; shift 2 ;;
    --actors) ACTORS="$2"; shift 2 ;;
    --report) REPORT="$2"; shift 2 ;;
    --images) IMAGES="$2"; shift 2 ;;
    --pack) PACK="$2"; shift 2 ;;
    --merge) MERGE=1; shift ;;
    -h|--help) sed -n '2,/^[^#]/{/^#/p}' "$0"; exit 0 ;;
    *) echo "experiment: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done

# The preset (configs/experiment/presets.yaml, the one place presets are
# defined): CONFIG, the GEN and PRETRAIN flags, SELECT and the call's defaults.
[ "${LAW_NO_SETUP:-0}" = 1 ] || scripts/setup.sh
export LAW_NO_SETUP=1
BIN=build/bin
PRESET_SH=$($BIN/law experiment-preset "$PRESET") || exit 2
eval "$PRESET_SH"
: "${SEEDS:=$PRESET_SEEDS}" "${PARTS:=$PRESET_PARTS}"
if [ -n "$PRESET_PACK" ]; then
  if [ -n "$PREREG" ]; then
    : "${PACK:=docs/results/preregistered}"
  else
    : "${PACK:=$PRESET_PACK}"
  fi
fi
[ "$MERGE" = 0 ] || [ -n "$PACK" ] || { echo "experiment: --merge needs --pack DIR (the pack to merge into)" >&2; exit 2; }
# check_seeds OPTION VALUE: N or A-B with A <= B; then SEEDS_FROM/SEEDS_TO of it.
check_seeds() {
  [[ "$2" =~ ^([1-9][0-9]*-)?[1-9][0-9]*$ ]] || {
    echo "experiment: $1 needs a positive number N or a range A-B, got '$2'" >&2
    exit 2
  }
  SEEDS_FROM=1 SEEDS_TO=$2
  [[ "$2" == *-* ]] && SEEDS_FROM=${2%-*} SEEDS_TO=${2#*-}
  [ "$SEEDS_FROM" -le "$SEEDS_TO" ] || { echo "experiment: $1 $2: the range ends before it starts" >&2; exit 2; }
}
check_seeds --seeds "$SEEDS"
SEED_FROM=$SEEDS_FROM SEED_TO=$SEEDS_TO
check_seeds --ablation-seeds "${ABLATION_SEEDS:-$SEEDS}"
ABL_FROM=$SEEDS_FROM ABL_TO=$SEEDS_TO
[[ "$ACTORS" =~ ^[1-9][0-9]*$ ]] || { echo "experiment: --actors needs a positive number, got '$ACTORS'" >&2; exit 2; }
for p in ${PARTS//,/ }; do
  case "$p" in main|ablation|r2r-like) ;; *) echo "experiment: unknown part '$p' in --parts (main, ablation, r2r-like)" >&2; exit 2 ;; esac
done
has_part() { [[ ",$PARTS," == *",$1,"* ]]; }
# The runs, seed by seed, so that an experiment cut short still holds every part's first seeds.
RUNS=()
for s in $(seq "$(( SEED_FROM < ABL_FROM ? SEED_FROM : ABL_FROM ))" "$(( SEED_TO > ABL_TO ? SEED_TO : ABL_TO ))"); do
  in_main=$(( s >= SEED_FROM && s <= SEED_TO )) in_abl=$(( s >= ABL_FROM && s <= ABL_TO ))
  [ $in_main = 1 ] && has_part main && RUNS+=("benchmark goal $s" "benchmark law-pano $s")
  [ $in_abl = 1 ] && has_part ablation && RUNS+=("benchmark law-step $s" "benchmark law-2 $s" "benchmark law-4 $s")
  [ $in_main = 1 ] && has_part r2r-like && RUNS+=("r2r-like goal $s" "r2r-like law-pano $s")
done
OUT="${OUT:-runs/experiments/law-vs-goal-$PRESET}"
if [ -z "$REPORT" ]; then
  if [ "$PRESET" = smoke ]; then
    REPORT="$OUT/RESULTS.md"
  elif [ -n "$PREREG" ]; then
    REPORT=docs/RESULTS.md
  else
    REPORT="${PACK:-docs/results/$PRESET}/RESULTS.md"
  fi
fi
# Pictures beside the report: images/ (docs/images/results for docs/RESULTS.md).
if [ -z "$IMAGES" ]; then
  IMAGES="$(dirname "$REPORT")/images"
  [ "$REPORT" = docs/RESULTS.md ] && IMAGES=docs/images/results
fi

mkdir -p "$OUT"
OUT_ABS=$(cd "$OUT" && pwd)
# Every run's DDS name carries this experiment's: two experiments on one machine
# (or one DDS domain) never reach each other's learners or actors.
RUN_TAG=$(printf '%s' "$OUT_ABS" | sha256sum | cut -c1-8)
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
# The oracles' settings the runs train with (dagger.stop_radius, dagger.law_lookahead; 0.5 m unless set).
config_number() { sed -n "s/.*[{ ,]$1: *\([0-9.]*\).*/\1/p" "$OUT/config.yaml" | head -n 1; }
ORACLE_STOP_RADIUS=$(config_number stop_radius)
ORACLE_STOP_RADIUS=${ORACLE_STOP_RADIUS:-0.5}
ORACLE_LOOKAHEAD=$(config_number law_lookahead)
ORACLE_LOOKAHEAD=${ORACLE_LOOKAHEAD:-0.5}
# A pre-registered experiment: the file must be committed and unchanged, and
# register this preset, config and every run of this call (law preregistration
# check); it fixes the test split and the checkpoint selection.
if [ -n "$PREREG" ]; then
  git ls-files --error-unmatch "$PREREG" > /dev/null 2>&1 && git diff --quiet HEAD -- "$PREREG" || {
    echo "experiment: $PREREG is not committed as it is: a pre-registration is committed before the test split is used" >&2
    exit 1
  }
  run_args=()
  for r in "${RUNS[@]}"; do
    read -r ds sup seed <<< "$r"
    run_args+=(--run "$ds/$sup/seed$seed")
  done
  REG=$($BIN/law preregistration check --file "$PREREG" --preset "$PRESET" --config "$OUT/config.yaml" \
    "${run_args[@]}") || exit 1
  eval "$REG"  # REG_COMMIT, TEST_DATASET, TEST_HOUSES, TEST_EPISODES, TEST_SEED, SELECT_SPLIT, SELECT_EPISODES
  [ "$SELECT_SPLIT" = val_seen ] && [ "$SELECT_EPISODES" = "$SELECT" ] || {
    echo "experiment: $PREREG selects on $SELECT_EPISODES of $SELECT_SPLIT, the $PRESET preset on $SELECT of val_seen" >&2
    exit 1
  }
  # Whether the code is the registered commit's (documents aside).
  CODE_AS_REGISTERED=false
  git diff --quiet "$REG_COMMIT" HEAD -- . ':(exclude)docs' ':(exclude)*.md' 2> /dev/null && CODE_AS_REGISTERED=true
  cp "$PREREG" "$OUT/preregistration.json"
fi
T0=$(date +%s)
# The wall time of every call so far: OUT/wall_s is rewritten after each run, so a call
# that is killed (between or during runs) still counts up to its last finished run.
WALL_BEFORE=$(cat "$OUT/wall_s" 2> /dev/null || echo 0)
save_wall() { echo $((WALL_BEFORE + $(date +%s) - T0)) > "$OUT/wall_s"; }
[ -s "$OUT/started" ] || date -u +%Y-%m-%dT%H:%M:%SZ > "$OUT/started"  # the first call's start
STARTED=$(cat "$OUT/started")
# The commits that made the experiment's files, in order, each once (OUT/commits):
# noted by every step that generates, trains or evaluates, so that the report names
# the code its runs were made with, not what is checked out when it is written.
# Likewise the command lines of the calls that made them (OUT/commands, each once):
# an experiment run in several calls into one OUT names them all.
CALL_COMMIT="$(git rev-parse --short HEAD 2> /dev/null || echo unknown)$(git diff --quiet HEAD 2> /dev/null || echo ' (with local changes)')"
CALL_COMMAND="$(echo "scripts/experiment-law-vs-goal.sh $ARGS" | sed 's/ *$//')"
note_call() {
  [ -s "$OUT/commits" ] && [ "$(tail -n 1 "$OUT/commits")" = "$CALL_COMMIT" ] || echo "$CALL_COMMIT" >> "$OUT/commits"
  grep -qxF -- "$CALL_COMMAND" "$OUT/commands" 2> /dev/null || echo "$CALL_COMMAND" >> "$OUT/commands"
}
log() { printf '[experiment %s, %s] %s\n' "$PRESET" "$(date -u -d @$(($(date +%s) - T0)) +%H:%M:%S)" "$*"; }

# ---- datasets: generated once, with their statistics and the oracles as agents
dataset() {  # dataset NAME PRESET
  local name="$1" preset="$2" dir="$OUT/datasets/$1"
  if [ ! -e "$dir/generation.json" ]; then
    log "dataset $name: law dataset gen --preset $preset ${GEN[*]}"
    note_call
    rm -rf "$dir"
    $BIN/law dataset gen --out "$dir" --preset "$preset" --seed 0 "${GEN[@]}"
  fi
  for split in train val_seen val_unseen; do
    [ -s "$dir/stats-$split.json" ] && continue
    $BIN/law dataset stats --episodes "$dir/$split/$split.json.gz" --gt "$dir/$split/${split}_gt.json.gz" \
      --scenes "$dir/scenes" --json 2> /dev/null > "$dir/stats-$split.json.tmp"
    mv "$dir/stats-$split.json.tmp" "$dir/stats-$split.json"
  done
  # The oracles as agents, with the STOP radius and look-ahead the runs train with
  # (OUT/config.yaml); files made with other settings (oracle-settings) are made again.
  local settings="stop_radius $ORACLE_STOP_RADIUS lookahead $ORACLE_LOOKAHEAD"
  if [ "$(cat "$dir/oracle-settings" 2> /dev/null || echo 'stop_radius 0.5 lookahead 0.5')" != "$settings" ]; then
    rm -f "$dir"/oracle-*-*.json
  fi
  for oracle in goal law-pano law-step; do
    for split in val_seen val_unseen; do
      local f="$dir/oracle-$oracle-$split.json"
      [ -s "$f" ] || $BIN/law eval-oracle --dataset "$dir" --split $split --oracle $oracle --out "$f" \
        --stop-radius "$ORACLE_STOP_RADIUS" --lookahead "$ORACLE_LOOKAHEAD" > /dev/null
    done
  done
  echo "$settings" > "$dir/oracle-settings"
  # A pre-registered experiment's test split, added to the dataset it names (its
  # houses are none of the other splits'; law dataset gen --test-only).
  if [ -n "$PREREG" ] && [ "$name" = "$TEST_DATASET" ]; then
    if [ ! -s "$dir/test/test.json.gz" ]; then
      log "dataset $name: law dataset gen --test-only --test-houses $TEST_HOUSES --test-episodes-per-house $TEST_EPISODES --test-seed $TEST_SEED"
      note_call
      $BIN/law dataset gen --out "$dir" --preset "$preset" --test-only --test-houses "$TEST_HOUSES" \
        --test-episodes-per-house "$TEST_EPISODES" --test-seed "$TEST_SEED"
    fi
    [ -s "$dir/stats-test.json" ] || {
      $BIN/law dataset stats --episodes "$dir/test/test.json.gz" --gt "$dir/test/test_gt.json.gz" \
        --scenes "$dir/scenes" --json 2> /dev/null > "$dir/stats-test.json.tmp"
      mv "$dir/stats-test.json.tmp" "$dir/stats-test.json"
    }
  fi
  # The dataset's encoders, pretrained on its training split's views (no
  # instruction, action or oracle): every run on it starts from them, frozen.
  if [ ${#PRETRAIN[@]} -gt 0 ] && [ ! -s "$dir/encoders.law" ]; then
    log "dataset $name: law pretrain-encoders ${PRETRAIN[*]}"
    local t=$(date +%s)
    $BIN/law pretrain-encoders --config "$OUT/config.yaml" --set dataset.dir="$dir" "${PRETRAIN[@]}" \
      --out "$dir/encoders.law.tmp" > "$dir/pretrain.log" 2>&1 || {
      echo "experiment: law pretrain-encoders on $dir failed (see $dir/pretrain.log)" >&2
      tail -n 5 "$dir/pretrain.log" >&2
      exit 1
    }
    echo $(($(date +%s) - t)) > "$dir/pretrain_wall_s"
    mv "$dir/encoders.law.tmp" "$dir/encoders.law"
  fi
}

# ---- runs: the service (learner + actors), then every checkpoint evaluated

# eval_into CKPT DS SPLIT FILE [ARGS...]: law eval, its time added to the run's eval_wall_s.
eval_into() {
  local ckpt="$1" ds="$2" split="$3" f="$4" t
  shift 4
  [ -s "$f" ] && return 0
  mkdir -p "$(dirname "$f")"
  note_call
  t=$(date +%s.%N)
  $BIN/law eval --checkpoint "$ckpt" --dataset "$OUT/datasets/$ds" --split "$split" --out "$f.tmp" "$@" \
    > "${f%.json}.log" 2>&1 || {
    echo "experiment: law eval of $ckpt on $split failed (see ${f%.json}.log):" >&2
    tail -n 5 "${f%.json}.log" >&2
    exit 1
  }
  mv "$f.tmp" "$f"
  awk -v before="$(cat "$EVAL_WALL" 2> /dev/null || echo 0)" -v now="$(date +%s.%N)" -v t="$t" \
    'BEGIN { printf "%.3f\n", before + now - t }' > "$EVAL_WALL.tmp" && mv "$EVAL_WALL.tmp" "$EVAL_WALL"
}

train_and_eval() {  # train_and_eval DATASET SUPERVISION SEED
  local ds="$1" sup="$2" seed="$3"
  local name="$ds-$sup-s$seed" dir="$OUT/runs/$ds-$sup-s$seed"
  local last
  last=$(printf '%s/checkpoints/ckpt-%06d.law' "$dir" "$ITERATIONS")
  if [ ! -e "$last" ]; then
    local resume=()
    [ -e "$dir/run.json" ] && resume=(--resume)
    mkdir -p "$dir"
    note_call
    local t=$(date +%s) enc=()
    [ ${#PRETRAIN[@]} -gt 0 ] && enc=(--set policy.encoders="$OUT_ABS/datasets/$ds/encoders.law" --set policy.freeze_encoders=true)
    DATASET="$OUT/datasets/$ds" deploy/run-local.sh --run-dir "$dir" --run "${name//-/_}_$RUN_TAG" \
      --config "$OUT/config.yaml" --actors "$ACTORS" \
      --no-eval "${resume[@]}" --set seed="$seed" --set dagger.supervision="$sup" "${enc[@]}" \
      --set checkpoints.keep=$((ITERATIONS + 1)) > "$OUT/runs/$name.log" 2>&1 || {
      echo "experiment: run $name failed (see $OUT/runs/$name.log; run the script again to resume it)" >&2
      tail -n 20 "$OUT/runs/$name.log" >&2
      exit 1
    }
    echo $(($(date +%s) - t + $(cat "$dir/train_wall_s" 2> /dev/null || echo 0))) > "$dir/train_wall_s"
  fi
  EVAL_WALL="$dir/eval_wall_s"
  # Selection: every checkpoint on val_seen's first SELECT episodes.
  for ckpt in "$dir"/checkpoints/ckpt-*.law; do
    eval_into "$ckpt" "$ds" val_seen "$dir/select/$(basename "$ckpt" .law).json" --first "$SELECT"
  done
  # The best on them (SR, then nDTW, then the later checkpoint) is the run's checkpoint
  # (law select-checkpoint reads the files evaluated above: it evaluates nothing again).
  $BIN/law select-checkpoint --run-dir "$dir" --dataset "$OUT/datasets/$ds" --split val_seen --first "$SELECT" \
    --out-dir "$dir/select" --selected "$dir/selected_iteration" > "$dir/select/chosen.log"
  local chosen
  chosen=$(printf 'ckpt-%06d' "$(cat "$dir/selected_iteration")")
  for split in val_seen val_unseen; do
    eval_into "$dir/checkpoints/$chosen.law" "$ds" $split "$dir/eval/$chosen/$split.json"
  done
  # The pre-registered evaluation on the test split: a look, noted before it runs
  # (an evaluation that fails or is cut short still counts; running it again is another).
  if [ -n "$PREREG" ] && [ "$ds" = "$TEST_DATASET" ] && [ ! -s "$dir/eval/$chosen/test.json" ]; then
    local looks="$OUT/test_looks.jsonl" n
    n=1
    [ -e "$looks" ] && n=$(($(wc -l < "$looks") + 1))
    printf '{"look": %d, "run": "%s/%s/seed%s", "checkpoint": "runs/%s/checkpoints/%s.law", "iteration": %d, "split": "test", "started": "%s", "why": "pre-registered: the checkpoint chosen on val_seen", "commit": "%s", "registered_commit": "%s", "code_as_registered": %s}\n' \
      "$n" "$ds" "$sup" "$seed" "$name" "$chosen" "$((10#${chosen#ckpt-}))" "$(date -u +%Y-%m-%dT%H:%M:%SZ)" \
      "$CALL_COMMIT" "$REG_COMMIT" "$CODE_AS_REGISTERED" >> "$looks"
    eval_into "$dir/checkpoints/$chosen.law" "$ds" test "$dir/eval/$chosen/test.json"
  fi
}

# Only the datasets this call's parts train on (a pack merged from other calls
# keeps theirs).
if has_part main || has_part ablation; then dataset benchmark benchmark; fi
if has_part r2r-like; then dataset r2r-like r2r-like; fi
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
  save_wall
done
save_wall
WALL=$(cat "$OUT/wall_s")

# ---- summary.json: what was run and where every file is
COMMIT="$(awk 'NR > 1 { printf ", then " } { printf "%s", $0 }' "$OUT/commits" 2> /dev/null)"
[ -n "$COMMIT" ] || COMMIT="$CALL_COMMIT (checked out when the summary was written)"
run_args=()
for r in "${RUNS[@]}"; do run_args+=(--run "$r"); done
$BIN/law experiment-summary --out "$OUT" --preset "$PRESET" --commit "$COMMIT" --started "$STARTED" --wall "$WALL" \
  --command "$CALL_COMMAND" --gen "${GEN[*]}" --select "$SELECT" "${run_args[@]}"
log "wrote $OUT/summary.json ($n runs, ${WALL} s)"
SUMMARY="$OUT/summary.json"
REPORT_ARGS=()
if [ -n "$PACK" ]; then
  # The compact copy the repository keeps (law experiment-pack, tools/experiment_pack.h):
  # per-episode results gzipped, train logs, throughput, the datasets' statistics;
  # the report is written from it, and what it computes from the datasets goes to
  # PACK/derived.json. --merge keeps the pack's runs of other calls.
  $BIN/law experiment-pack "$OUT" "$PACK" $([ "$MERGE" = 1 ] && echo --merge) || {
    echo "experiment: packing $OUT into $PACK failed" >&2
    exit 1
  }
  SUMMARY="$PACK/summary.json"
  REPORT_ARGS=(--write-derived "$PACK/derived.json")
  log "packed the results into $PACK ($(du -sh "$PACK" | cut -f1))"
fi
mkdir -p "$IMAGES"
$BIN/law experiment-report --summary "$SUMMARY" --out "$REPORT" --images "$IMAGES" "${REPORT_ARGS[@]}" \
  --image-prefix "$(realpath -m --relative-to="$(dirname "$REPORT")" "$IMAGES")"
log "wrote $REPORT and its pictures in $IMAGES"
