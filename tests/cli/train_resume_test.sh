#!/usr/bin/env bash
# `law train` killed with SIGKILL and resumed ends with the same iteration count
# and dataset size as a run that was never killed; a damaged newest checkpoint is
# skipped on resume; `law eval` reads the checkpoint. Usage: train_resume_test.sh PATH/TO/law
set -u
LAW="$1"
DIR=$(mktemp -d)
trap 'kill -9 $PID 2>/dev/null; rm -rf "$DIR"' EXIT
PID=0
fail=0
check() { if eval "$2"; then echo "ok: $1"; else echo "FAILED: $1"; fail=1; fi; }

"$LAW" dataset gen --out "$DIR/ds" --houses 2 --val-unseen-houses 0 --episodes-per-house 8 --val-episodes-per-house 2 --seed 4 --two-floor-every 0 > /dev/null 2>&1
GLOVE="$(dirname "$0")/../../../shared/data/r2r_vlnce_v1-3/embeddings.json.gz"
cat > "$DIR/cfg.yaml" <<YAML
seed: 3
dataset: {dir: $DIR/ds}
policy: {hidden: 32, text_hidden: 16, depth_size: 16, rgb_size: 16, depth_channels: 8, rgb_channels: 8, spatial_embed: 4, depth_out: 8, rgb_out: 8, glove: $GLOVE}
dagger: {iterations: 4, update_size: 6, epochs: 2, batch_size: 3, p: 0.5}
collect: {envs: 3, max_steps: 120}
YAML

"$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/clean" > "$DIR/clean.txt" 2> "$DIR/clean.err"
check "uninterrupted run completes" "grep -q '4 DAgger iterations done (this run started at 0), 24 episodes' $DIR/clean.txt"
check "the run logs each iteration and plots its curves" "[ \$(wc -l < $DIR/clean/train_log.jsonl) -eq 4 ] && [ -s $DIR/clean/training.png ]"

# Kill -9 once the first checkpoint exists, in the middle of the next iteration.
"$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/killed" > /dev/null 2>&1 &
PID=$!
for i in $(seq 1 600); do
  [ -e "$DIR/killed/checkpoints/ckpt-000001.law" ] && break
  sleep 0.1
done
sleep 0.3
kill -9 $PID 2>/dev/null
wait $PID 2>/dev/null
check "the run was killed before it finished" "[ ! -e $DIR/killed/checkpoints/ckpt-000004.law ]"
"$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/killed" 2> "$DIR/again.err"; rc=$?
check "restarting without --resume is refused" "[ $rc -ne 0 ] && grep -q 'pass --resume' $DIR/again.err"
"$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/killed" --resume > "$DIR/resumed.txt" 2> "$DIR/resumed.err"
check "resumed run ends like the uninterrupted one" "grep -q '4 DAgger iterations done (this run started at [1-3]), 24 episodes' $DIR/resumed.txt"

# A damaged newest checkpoint is passed over.
LATEST=$(ls "$DIR/clean/checkpoints"/ckpt-*.law | tail -1)
printf 'garbage' | dd of="$LATEST" bs=1 seek=100 conv=notrunc 2>/dev/null
"$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/clean" --resume --set dagger.iterations=4 > "$DIR/fallback.txt" 2> "$DIR/fallback.err"
check "resume skips a damaged checkpoint and redoes its iteration" "grep -q 'skipping damaged checkpoint' $DIR/fallback.err && grep -q 'this run started at 3), 24 episodes' $DIR/fallback.txt"

"$LAW" eval --checkpoint "$DIR/clean/checkpoints/ckpt-000004.law" --dataset "$DIR/ds" --split val_seen --out "$DIR/res.json" --render 1 --render-dir "$DIR/renders" > "$DIR/eval.txt" 2>/dev/null
check "eval prints the metrics table" "grep -q 'TL .*NE .*OS .*SR .*SPL .*nDTW .*SDTW .*WA' $DIR/eval.txt"
check "eval writes results.json and a map" "grep -q '\"positions\"' $DIR/res.json && ls $DIR/renders/*.png > /dev/null"
head -c 200 "$DIR/clean/checkpoints/ckpt-000004.law" > "$DIR/trunc.law"
"$LAW" eval --checkpoint "$DIR/trunc.law" --dataset "$DIR/ds" --split val_seen 2> "$DIR/err.txt"; rc=$?
check "a truncated checkpoint is refused" "[ $rc -ne 0 ] && grep -q 'trunc.law' $DIR/err.txt"

if [ $fail -ne 0 ]; then exit 1; fi
echo "train_resume_test: all checks passed"
