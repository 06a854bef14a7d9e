#!/usr/bin/env bash
# The main job on the embedded default, on this machine. Until the distributed
# learner/actor service exists this runs the most complete pipeline built so far:
# generate a procedural house, build its navmesh, draw its map and a first-person
# RGB-D view, and step a batch of simulators with a random agent, reporting steps/s.
# Outputs land in runs/local/ (override with OUT=...).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
OUT="${OUT:-runs/local}"
SEED="${SEED:-0}"
mkdir -p "$OUT"
LAW=build/bin/law
$LAW scene gen --seed "$SEED" --min-rooms 8 --max-rooms 10 --out "$OUT/scenes" --name house
$LAW scene gen --seed "$SEED" --floors 2 --out "$OUT/scenes" --name house2
$LAW scene map --scene "$OUT/scenes/house.glb" --out "$OUT/house_map.png"
$LAW scene map --scene "$OUT/scenes/house2.glb" --out "$OUT/house2_map.png"
$LAW scene render --scene "$OUT/scenes/house.glb" --out "$OUT/house_view.png"
$LAW sim run --scene "$OUT/scenes/house.glb" --envs "${ENVS:-8}" --steps "${STEPS:-40000}"
echo "run-local: pictures in $OUT/ (house_map.png, house2_map.png, house_view.png)"
