#!/usr/bin/env bash
# Evaluation throughput: `law eval` (W workers x K episodes, one batched greedy
# forward per step) against `law eval --per-episode` (one simulator and one
# policy per episode, episodes in parallel: the path it replaced), at the same
# checkpoint, split and workers, side by side; each path twice, interleaved,
# the better of each kept. Both must give the same metrics (checked).
# Writes OUT (default build/bench-eval.json: [{"name", "value", "unit",
# "baseline"?, "ratio"?}]). Needs a build (scripts/setup.sh).
# The checkpoint: one short `law train` iteration at the experiment preset's
# model size (configs/experiment/four-hour.yaml), cached in build/bench-eval/.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=build/bin
OUT=${1:-build/bench-eval.json}
W=build/bench-eval
EPISODES=${BENCH_EVAL_EPISODES:-200}
mkdir -p "$W"
if [ ! -e "$W/data/.done" ]; then
  rm -rf "$W/data" "$W/run"
  $BIN/law dataset gen --out "$W/data" --houses 3 --val-unseen-houses 8 --episodes-per-house 10 \
    --val-episodes-per-house 25 --seed 5 > "$W/dataset.log" 2>&1
  touch "$W/data/.done"
fi
CKPT=$W/run/checkpoints/ckpt-000001.law
if [ ! -e "$CKPT" ]; then
  rm -rf "$W/run"
  $BIN/law train --config configs/experiment/four-hour.yaml --run-dir "$W/run" --set dataset.dir="$W/data" \
    --set dagger.iterations=1 \
    --set dagger.tf_episodes=30 --set dagger.tf_epochs=2 > "$W/train.log" 2>&1
fi
# run MODE: seconds of one `law eval` (MODE batched or per-episode); its table in $W/MODE.log
run() {
  local flag=() t0 t1
  [ "$1" = per-episode ] && flag=(--per-episode)
  t0=$(date +%s.%N)
  $BIN/law eval --checkpoint "$CKPT" --dataset "$W/data" --split val_unseen --first "$EPISODES" --max-steps 250 \
    "${flag[@]}" > "$W/$1.log" 2>&1
  t1=$(date +%s.%N)
  python3 -c "print($t1 - $t0)"
}
B1=$(run batched); P1=$(run per-episode); B2=$(run batched); P2=$(run per-episode)
table() { grep -A1 ' TL ' "$W/$1.log" | tail -1; }
if [ "$(table batched)" != "$(table per-episode)" ]; then
  echo "bench-eval: the two paths disagree:" >&2
  table batched >&2
  table per-episode >&2
  exit 1
fi
python3 - "$OUT" "$EPISODES" "$B1" "$B2" "$P1" "$P2" <<'PY'
import json, sys
out, n = sys.argv[1], int(sys.argv[2])
b, p = min(map(float, sys.argv[3:5])), min(map(float, sys.argv[5:7]))
res = [{"name": "eval_batched_episodes_per_s", "value": n / b, "unit": "episodes/s",
        "baseline": n / p, "ratio": p / b},
       {"name": "eval_per_episode_episodes_per_s", "value": n / p, "unit": "episodes/s"}]
json.dump(res, open(out, "w"), indent=2)
for e in res:
    print(f"{e['name']:40s} {e['value']:10.1f} {e['unit']}" + (f"  (baseline {e['baseline']:.1f}, x{e['ratio']:.2f})" if "ratio" in e else ""))
PY
echo "metrics (both paths): $(table batched)"
