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

# clear_error NAME PATTERN CMD...: for the service binaries (whose flag errors are CLI11's):
# exits 1..125 but not 124 (not a signal, not an abort, not the 60 s timeout), PATTERN in its output, no uncaught exception.
clear_error() {
  local name="$1" pattern="$2"
  shift 2
  timeout 60 "$@" > "$DIR/out.txt" 2> "$DIR/err.txt"
  local rc=$?
  check "$name" "[ $rc -ge 1 ] && [ $rc -le 125 ] && [ $rc -ne 124 ] && cat $DIR/out.txt $DIR/err.txt | grep -q -- \"$pattern\" && ! grep -q 'terminate called' $DIR/err.txt"
}
BIN=$(dirname "$LAW")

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
one_error "a --min-progress that is not metres or 'off'" "min-progress.*'abc'" "$LAW" dataset gen --out "$DIR/ds_mp" --min-progress abc
clear_error "an unknown dataset preset" "preset: r2r not in" "$LAW" dataset gen --out "$DIR/ds_pr" --preset r2r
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

# --- Bad input (docs/RELIABILITY.md, "Bad input"): configs and --set overrides.
N=0
one_error "a config file that is not there" "nothere.yaml" "$LAW" train --config "$DIR/nothere.yaml" --run-dir "$DIR/rb"
one_error "a misspelt config key" "unknown key 'dagger.iteratons'" "$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/rb$((++N))" --set dagger.iteratons=3
one_error "a config value of the wrong type" "dagger.iterations.*many" "$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/rb$((++N))" --set dagger.iterations=many
one_error "a NaN learning rate" "lr nan" "$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/rb$((++N))" --set dagger.lr=.nan
one_error "an iteration count beyond int" "dagger.iterations.*99999999999" "$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/rb$((++N))" --set dagger.iterations=99999999999
one_error "a negative env count" "envs -3" "$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/rb$((++N))" --set collect.envs=-3
one_error "a huge env count" "collect.envs 1000000" "$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/rb$((++N))" --set collect.envs=1000000
one_error "an unknown policy model" "policy model 'transformer'" "$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/rb$((++N))" --set policy.model=transformer
one_error "an odd hidden size" "hidden must be even, got 15" "$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/rb$((++N))" --set policy.hidden=15
one_error "a --set without '='" "override 'dagger.iterations' is not key=value" "$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/rb$((++N))" --set dagger.iterations
printf 'just a string\n' > "$DIR/scalar.yaml"
one_error "a config that is not a mapping" "top level must be a mapping" "$LAW" train --config "$DIR/scalar.yaml" --run-dir "$DIR/rb"
# Dataset files.
one_error "a dataset directory that is not there" "/nonexistent/ds" "$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/rb$((++N))" --set dataset.dir=/nonexistent/ds
cp -r "$DIR/ds" "$DIR/dst"
head -c 200 "$DIR/ds/train/train.json.gz" > "$DIR/dst/train/train.json.gz"
one_error "a truncated training split" "train.json.gz.*truncated" "$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/rb$((++N))" --set dataset.dir="$DIR/dst"
printf '{"episodes": [' | gzip > "$DIR/dst/train/train.json.gz"
one_error "an episodes file that is not JSON" "train.json.gz" "$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/rb$((++N))" --set dataset.dir="$DIR/dst"
one_error "a GloVe file that is not there" "/nonexistent/embeddings.json.gz" "$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/rb$((++N))" --set policy.glove_path=/nonexistent/embeddings.json.gz
R2R="$(cd "$(dirname "$0")/../.." && pwd)/../shared/data/r2r_vlnce_v1-3"
head -c 3000 "$R2R/embeddings.json.gz" > "$DIR/emb.json.gz"
one_error "a truncated GloVe file" "emb.json.gz" "$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/rb$((++N))" --set policy.glove_path="$DIR/emb.json.gz" --set policy.embed_dim=50 --set policy.vocab_size=2504
one_error "an episode id the split does not hold" "episode '99999' is not in split train" "$LAW" episode show --dataset "$DIR/ds" --split train --episode 99999 --out "$DIR/ep.png"
one_error "a split that is not there" "val_nope" "$LAW" eval-oracle --dataset "$DIR/ds" --split val_nope --oracle goal
# Scenes and their sidecars.
"$LAW" scene gen --seed 5 --out "$DIR/sc" > /dev/null 2>&1
cp "$DIR/sc/house_5.glb" "$DIR/sc/h.glb"
printf '{not json' > "$DIR/sc/h.semantics.json"
one_error "a scene whose semantics sidecar is not JSON" "h.semantics.json" "$LAW" scene map --scene "$DIR/sc/h.glb" --out "$DIR/m.png"
sed 's/"version": 1/"version": 7/' "$DIR/sc/house_5.semantics.json" > "$DIR/sc/h.semantics.json"
one_error "a semantics sidecar of another version" "unsupported version 7" "$LAW" scene map --scene "$DIR/sc/h.glb" --out "$DIR/m.png"
clear_error "an up axis that is not y or z" "--up-axis: w not in" "$LAW" scene map --scene "$DIR/sc/house_5.glb" --out "$DIR/m.png" --up-axis w
printf 'not a navmesh' > "$DIR/sc/house_5.navmesh"
"$LAW" scene map --scene "$DIR/sc/house_5.glb" --out "$DIR/m.png" > "$DIR/out.txt" 2> "$DIR/err.txt"
check "a corrupt navmesh cache is rebuilt, not trusted (exit 0)" "[ $? -eq 0 ] && [ \$(head -c 4 $DIR/sc/house_5.navmesh) = LAWN ]"
# Checkpoints and a model config that does not match.
CK="$DIR/ok/checkpoints/ckpt-000001.law"
printf 'not a checkpoint at all, but long enough for a header' > "$DIR/garbage.law"
one_error "a checkpoint that is garbage" "garbage.law.*magic" "$LAW" eval --checkpoint "$DIR/garbage.law" --dataset "$DIR/ds" --split val_seen
python3 -c "
import struct, zlib, sys
b = bytearray(open('$CK', 'rb').read()); b[4:8] = struct.pack('<I', 9); b[20:24] = struct.pack('<I', zlib.crc32(bytes(b[:20])))
open('$DIR/v9.law', 'wb').write(b)"
one_error "a checkpoint of a newer format version" "v9.law.*format version 9" "$LAW" eval --checkpoint "$DIR/v9.law" --dataset "$DIR/ds" --split val_seen
python3 -c "
b = bytearray(open('$CK', 'rb').read()); b[len(b) // 2] ^= 1; open('$DIR/flip.law', 'wb').write(b)"
one_error "a checkpoint with one flipped byte" "flip.law.*payload CRC mismatch" "$LAW" eval --checkpoint "$DIR/flip.law" --dataset "$DIR/ds" --split val_seen
one_error "a checkpoint that is not there" "nothere.law" "$LAW" eval --checkpoint "$DIR/nothere.law" --dataset "$DIR/ds" --split val_seen
cp -r "$DIR/ok" "$DIR/okr"
"$LAW" store stats --run-dir "$DIR/okr" --json > "$DIR/before.json" 2> /dev/null
one_error "resuming with another policy config" "hidden 32 vs 16" "$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/okr" --resume --set dagger.iterations=2 --set policy.hidden=32
"$LAW" store stats --run-dir "$DIR/okr" --json > "$DIR/after.json" 2> /dev/null
check "... and the refused resume left the store and checkpoint as they were" "cmp -s $DIR/before.json $DIR/after.json && [ -s $DIR/okr/checkpoints/ckpt-000001.law ] && [ ! -e $DIR/okr/checkpoints/ckpt-000002.law ]"
# Run directories and the trajectory store.
cp -r "$DIR/ok" "$DIR/okj"
printf 'garbage' > "$DIR/okj/run.json"
one_error "a run.json that is not JSON" "run.json" "$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/okj" --resume --set dagger.iterations=2
printf '{"run_id": 7}\n' > "$DIR/okj/run.json"
one_error "a run.json whose run_id is a number" 'run.json: expected {.run_id' "$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/okj" --resume --set dagger.iterations=2
printf '{"run_id": "zz"}\n' > "$DIR/okj/run.json"
one_error "a run.json whose run_id is not hex" "run_id 'zz' is not a non-zero 64-bit hex number" "$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/okj" --resume --set dagger.iterations=2
mkdir -p "$DIR/gs"
head -c 5000 /dev/urandom > "$DIR/gs/trajectories.log"
"$LAW" store stats --run-dir "$DIR/gs" > "$DIR/out.txt" 2> "$DIR/err.txt"; rc=$?
check "a store of random bytes: no crash, the damage is reported" "[ $rc -le 1 ] && cat $DIR/out.txt $DIR/err.txt | grep -qi 'torn\|damage'"
# The service binaries' flags.
clear_error "law-learner: a config that is not there" "nothere.yaml" "$BIN/law-learner" --config "$DIR/nothere.yaml" --run-dir "$DIR/sl"
clear_error "law-learner: a domain that is not a number" "--domain" "$BIN/law-learner" --config "$DIR/cfg.yaml" --run-dir "$DIR/sl" --domain abc
clear_error "law-learner: an unknown flag" "--actors" "$BIN/law-learner" --config "$DIR/cfg.yaml" --run-dir "$DIR/sl" --actors 3
clear_error "law-learner: a run name with a slash" "a/b" "$BIN/law-learner" --config "$DIR/cfg.yaml" --run-dir "$DIR/sl" --run a/b --domain 90
clear_error "law-learner: a bad --set" "lr -1" "$BIN/law-learner" --config "$DIR/cfg.yaml" --run-dir "$DIR/sl" --set dagger.lr=-1
clear_error "law-actor: an actor id that is not a number" "--actor-id" "$BIN/law-actor" --config "$DIR/cfg.yaml" --run-dir "$DIR/sa" --actor-id x
clear_error "law-actor: an actor id beyond 32 bits" "--actor-id" "$BIN/law-actor" --config "$DIR/cfg.yaml" --run-dir "$DIR/sa" --actor-id 99999999999
clear_error "law-actor: no --actor-id" "actor-id" "$BIN/law-actor" --config "$DIR/cfg.yaml" --run-dir "$DIR/sa"
clear_error "law-actor: a dataset that is not there" "/nonexistent/ds" "$BIN/law-actor" --config "$DIR/cfg.yaml" --run-dir "$DIR/sa" --actor-id 0 --domain 90 --run badinput$$ --set dataset.dir=/nonexistent/ds

finish errors_test
