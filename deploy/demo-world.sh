#!/usr/bin/env bash
# A tour of the world and the one-process pipeline (what deploy/run-local.sh
# builds on): a procedural house (map and first-person RGB-D view), a batch of
# simulators with a random agent (steps/s), the default procedural VLN-CE dataset,
# the picture of one episode, the goal and LAW oracles scored over val_unseen with
# every metric, and a short LAW-pano DAgger run in one process (`law train`)
# evaluated on val_unseen. Outputs land in runs/demo/ (override with OUT=...).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
OUT="${OUT:-runs/demo}"
SEED="${SEED:-0}"
mkdir -p "$OUT"
LAW=build/bin/law
$LAW scene gen --seed "$SEED" --min-rooms 8 --max-rooms 10 --out "$OUT/scenes" --name house
$LAW scene gen --seed "$SEED" --floors 2 --out "$OUT/scenes" --name house2
$LAW scene map --scene "$OUT/scenes/house.glb" --out "$OUT/house_map.png"
$LAW scene map --scene "$OUT/scenes/house2.glb" --out "$OUT/house2_map.png"
$LAW scene render --scene "$OUT/scenes/house.glb" --out "$OUT/house_view.png"
$LAW sim run --scene "$OUT/scenes/house.glb" --envs "${ENVS:-8}" --steps "${STEPS:-40000}"
$LAW dataset gen --out "$OUT/dataset" --seed "$SEED"
$LAW dataset stats --episodes "$OUT/dataset/train/train.json.gz" --gt "$OUT/dataset/train/train_gt.json.gz" \
  --scenes "$OUT/dataset/scenes" --plot "$OUT/ndtw_shortest_vs_reference.png"
FIRST=$(zcat "$OUT/dataset/val_unseen/val_unseen.json.gz" | grep -o '"episode_id":[0-9]*' | head -1 | cut -d: -f2)
$LAW episode show --dataset "$OUT/dataset" --split val_unseen --episode "$FIRST" --out "$OUT/episode_$FIRST.png"
for ORACLE in goal law-pano law-step law-4; do
  $LAW eval-oracle --dataset "$OUT/dataset" --split val_unseen --oracle "$ORACLE" --out "$OUT/results_$ORACLE.json"
done
rm -rf "$OUT/train"
$LAW train --config configs/cpu_default.yaml --run-dir "$OUT/train" --set dataset.dir="$OUT/dataset" \
  --set dagger.iterations="${ITERATIONS:-2}" --set dagger.update_size="${UPDATE_SIZE:-60}" --set dagger.epochs=2
$LAW store stats --run-dir "$OUT/train"
LAST=$(ls "$OUT/train/checkpoints"/ckpt-*.law | tail -1)
$LAW eval --checkpoint "$LAST" --dataset "$OUT/dataset" --split val_unseen --out "$OUT/results_cma_law_pano.json" \
  --render 3 --render-dir "$OUT/eval_maps"
echo "demo-world: pictures in $OUT/ (house_map.png, house2_map.png, house_view.png, episode_$FIRST.png, ndtw_shortest_vs_reference.png, eval_maps/)"
