#!/usr/bin/env bash
# Errors are values: each input that once escaped as an exception, an unchecked
# write or a dropped Status now ends the command with exit 1 and exactly one
# `error:` line naming the thing, and nothing claims success.
# Usage: errors_test.sh PATH/TO/law
source "$(dirname "$0")/lib.sh"
# one_error NAME PATTERN CMD...: exit 1, one error line matching PATTERN, no crash.
one_error() {
  local name="$1" pattern="$2"
  shift 2
  "$@" > "$DIR/out.txt" 2> "$DIR/err.txt"
  local rc=$?
  check "$name" "[ $rc -eq 1 ] && [ \$(grep -c '^error:' $DIR/err.txt) -eq 1 ] && grep -q -- \"$pattern\" $DIR/err.txt && ! grep -q 'terminate called' $DIR/err.txt && ! grep -q '^wrote' $DIR/out.txt"
}

"$LAW" dataset gen --out "$DIR/ds" --houses 1 --val-unseen-houses 0 --episodes-per-house 3 --val-episodes-per-house 2 --seed 2 --two-floor-every 0 > /dev/null 2>&1
cat > "$DIR/cfg.yaml" <<YAML
dataset: {dir: $DIR/ds}
policy: {hidden: 16, text_hidden: 8, depth_size: 16, rgb_size: 16, depth_channels: 4, rgb_channels: 4, spatial_embed: 2, depth_out: 4, rgb_out: 4}
dagger: {iterations: 1, update_size: 2, epochs: 1, batch_size: 2}
collect: {envs: 2, max_steps: 40}
YAML

one_error "a --set value that is not YAML" "override 'dagger.iterations=\[1'" \
  "$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/r1" --set 'dagger.iterations=[1'
printf '[a, b]: 1\n' > "$DIR/seqkey.yaml"
one_error "a config whose key is a sequence" "not valid YAML" "$LAW" train --config "$DIR/seqkey.yaml" --run-dir "$DIR/r2"
mkdir -p "$DIR/r3/config.yaml"
one_error "a run dir whose config.yaml cannot be written" "r3/config.yaml" "$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/r3"
one_error "a run dir that cannot be created" "cannot create run directory" "$LAW" train --config "$DIR/cfg.yaml" --run-dir /dev/null/run
one_error "a dataset output that cannot be created" "/dev/null/ds" "$LAW" dataset gen --out /dev/null/ds --houses 1 --val-unseen-houses 0 --episodes-per-house 1 --val-episodes-per-house 0
one_error "a histogram PNG that cannot be written" "/dev/null/h.png" \
  "$LAW" dataset stats --episodes "$DIR/ds/train/train.json.gz" --gt "$DIR/ds/train/train_gt.json.gz" --scenes "$DIR/ds/scenes" --plot /dev/null/h.png
"$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/ok" > /dev/null 2>&1
check "a tiny run trains (for the eval cases)" "[ -s $DIR/ok/checkpoints/ckpt-000001.law ]"
one_error "a render dir that cannot be created" "cannot create render directory '/dev/null/r'" \
  "$LAW" eval --checkpoint "$DIR/ok/checkpoints/ckpt-000001.law" --dataset "$DIR/ds" --split val_seen --render 1 --render-dir /dev/null/r
one_error "a store that is not there" "no trajectory store" "$LAW" store stats --run-dir "$DIR/nothing"
printf 'garbage' > "$DIR/ds/val_seen/val_seen_gt.json.gz"
one_error "a damaged ground-truth file is an error, not an empty gt" "val_seen_gt.json.gz" \
  "$LAW" eval --checkpoint "$DIR/ok/checkpoints/ckpt-000001.law" --dataset "$DIR/ds" --split val_seen

finish errors_test
