#!/usr/bin/env bash
# `law train` killed with SIGKILL at chosen points (the LAW_CRASH_AT fault seam:
# mid-collection, in a torn store append, mid-training, right after a checkpoint)
# and resumed stores exactly the episodes per iteration that a run never killed
# stores, with no duplicates; two runs with the same seed get different run ids;
# a damaged newest checkpoint is skipped on resume; `law eval` reads the
# checkpoint and refuses a truncated one. Usage: train_resume_test.sh PATH/TO/law
source "$(dirname "$0")/lib.sh"

"$LAW" dataset gen --out "$DIR/ds" --houses 2 --val-unseen-houses 0 --episodes-per-house 8 --val-episodes-per-house 2 --seed 4 --two-floor-every 0 > /dev/null 2>&1
GLOVE="$(dirname "$0")/../../../shared/data/r2r_vlnce_v1-3/embeddings.json.gz"
cat > "$DIR/cfg.yaml" <<YAML
seed: 3
dataset: {dir: $DIR/ds}
policy: {hidden: 32, text_hidden: 16, depth_size: 16, rgb_size: 16, depth_channels: 8, rgb_channels: 8, spatial_embed: 4, depth_out: 8, rgb_out: 8, glove: $GLOVE}
dagger: {iterations: 4, update_size: 6, epochs: 2, batch_size: 3, p: 0.5}
collect: {envs: 3, max_steps: 120}
YAML

# The episodes a run stored, as sorted "iteration episode_id" lines.
episodes() { "$LAW" store list --run-dir "$1" | awk '!/^#/ {print $2, $7}' | sort; }

"$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/clean" > "$DIR/clean.txt" 2> "$DIR/clean.err"
check "uninterrupted run completes" "grep -q '4 DAgger iterations done (this run started at 0), 24 episodes' $DIR/clean.txt"
check "the run logs each iteration and plots its curves" "[ \$(wc -l < $DIR/clean/train_log.jsonl) -eq 4 ] && [ -s $DIR/clean/training.png ]"
episodes "$DIR/clean" > "$DIR/clean.ids"
check "the clean run stored 6 episodes in each of 4 iterations" "[ \$(awk '{print \$1}' $DIR/clean.ids | uniq -c | awk '\$1 == 6' | wc -l) -eq 4 ]"

# law store labels: per supervision, from the store; with --dataset, where each
# episode's first STOP label falls. The LAW-pano oracle says STOP only within
# 0.5 m (geodesic) of its final waypoint, the goal, so no measured distance exceeds it.
"$LAW" store labels --run-dir "$DIR/clean" --json > "$DIR/labels.json"
check "store labels counts the 24 episodes, no STOP distances without a dataset" \
  "python3 -c \"import json; v = json.load(open('$DIR/labels.json'))['law-pano']; assert v['episodes'] == 24 and v['stop_to_goal_measured'] == 0 and v['stop_to_goal_mean'] is None, v\""
"$LAW" store labels --run-dir "$DIR/clean" --dataset "$DIR/ds" --json > "$DIR/labels-ds.json"
check "store labels with the dataset: every STOP label within 0.5 m of the goal" \
  "python3 -c \"import json; v = json.load(open('$DIR/labels-ds.json'))['law-pano']; n = v['stop_to_goal_measured']; assert n == 24 - v['episodes_without_a_stop_label'] and n > 0 and 0 <= v['stop_to_goal_mean'] <= v['stop_to_goal_p90'] <= 0.5 + 1e-3, v\""
"$LAW" store labels --run-dir "$DIR/clean" --by-iteration --json > "$DIR/labels-it.json"
check "store labels --by-iteration: 6 episodes in each of 4 iterations" \
  "python3 -c \"import json; v = json.load(open('$DIR/labels-it.json')); assert sorted(v) == ['law-pano it %d' % i for i in range(4)] and all(x['episodes'] == 6 for x in v.values()), v\""
# Turn-backs (a label turning back the way the step before turned): none while the
# oracle drives (iteration 0, beta 1: it never turns back on itself); once the
# policy's sampled moves are mixed in, it corrects some of them.
check "store labels: no turn-backs at beta 1, some after" \
  "python3 -c \"import json; v = json.load(open('$DIR/labels-it.json')); t = [v['law-pano it %d' % i]['turn_backs_per_episode'] for i in range(4)]; assert t[0] == 0 and max(t[1:]) > 0, t\""

# law sim replay: the stored trajectories (teacher-forced and DAgger iterations, the
# policy's sampled actions among them) stepped again from their episodes' starts
# reproduce every stored pose; another dataset with the same episode ids does not,
# and is refused; a split without the episodes is refused, naming the episode.
STEPS=$("$LAW" store list --run-dir "$DIR/clean" --labels | awk '!/^#/ {n += length($8)} END {print n}')
"$LAW" sim replay --run-dir "$DIR/clean" --dataset "$DIR/ds" --envs 2 > "$DIR/replay.txt" 2> "$DIR/replay.err"
check "sim replay steps all 24 episodes and reproduces each of the $STEPS stored poses" \
  "grep -q 'replay: $STEPS steps of 24 episodes over 2 envs.*; 0 of $STEPS poses differ' $DIR/replay.txt"
"$LAW" dataset gen --out "$DIR/ds5" --houses 2 --val-unseen-houses 0 --episodes-per-house 8 --val-episodes-per-house 2 --seed 5 --two-floor-every 0 > /dev/null 2>&1
"$LAW" sim replay --run-dir "$DIR/clean" --dataset "$DIR/ds5" > /dev/null 2> "$DIR/replay5.err"; rc=$?
check "sim replay against another dataset fails and says the poses differ" \
  "[ $rc -ne 0 ] && grep -q 'replayed poses differ from the stored ones: is $DIR/ds5 the dataset' $DIR/replay5.err"
"$LAW" sim replay --run-dir "$DIR/clean" --dataset "$DIR/ds" --split val_seen > /dev/null 2> "$DIR/replay-vs.err"; rc=$?
check "sim replay refuses a split without the stored episodes, naming one" \
  "[ $rc -ne 0 ] && grep -q \"record 0: episode '.*' is not in $DIR/ds/val_seen\" $DIR/replay-vs.err"

# Each crash point: killed there, then resumed.
for point in collect.appended:9 store.append.torn:14 trainer.step:6 checkpoint.saved:2; do
  name=${point//[:.]/_}
  LAW_CRASH_AT=$point "$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/$name" > /dev/null 2>&1; rc=$?
  check "$point: the run was killed there (SIGKILL)" "[ $rc -eq 137 ] && [ ! -e $DIR/$name/checkpoints/ckpt-000004.law ]"
  "$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/$name" --resume > "$DIR/$name.txt" 2> "$DIR/$name.err"
  check "$point: resumed run ends like the uninterrupted one" "grep -q '4 DAgger iterations done (this run started at [0-3]), 24 episodes' $DIR/$name.txt"
  episodes "$DIR/$name" > "$DIR/$name.ids"
  check "$point: same episodes per iteration as the uninterrupted run" "diff $DIR/clean.ids $DIR/$name.ids > /dev/null"
  check "$point: nothing stored twice" "\"$LAW\" store stats --run-dir $DIR/$name --json | grep -q '\"duplicates\":0'"
done
check "a torn append is cut on resume and reported" "grep -q 'cutting a torn tail' $DIR/store_append_torn_14.err"
check "two runs with the same seed have different run ids" "! cmp -s $DIR/clean/run.json $DIR/collect_appended_9/run.json"

"$LAW" train --config "$DIR/cfg.yaml" --run-dir "$DIR/clean" 2> "$DIR/again.err"; rc=$?
check "restarting without --resume is refused" "[ $rc -ne 0 ] && grep -q 'pass --resume' $DIR/again.err"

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

# Checkpoint averaging: the mean of a checkpoint with itself acts exactly as it does;
# the mean of two loads and evaluates; a damaged input is refused, naming it.
C4="$DIR/clean/checkpoints/ckpt-000004.law"
"$LAW" average-checkpoints "$C4" "$C4" --out "$DIR/self.law" > /dev/null 2>&1
"$LAW" eval --checkpoint "$DIR/self.law" --dataset "$DIR/ds" --split val_seen --out "$DIR/self.json" > /dev/null 2>&1
check "the mean of a checkpoint with itself has its results, episode for episode" \
  "python3 -c \"import json,sys; a,b=(json.load(open(f))['episodes'] for f in sys.argv[1:]); sys.exit(a != b)\" $DIR/res.json $DIR/self.json"
PREV=$(ls "$DIR/clean/checkpoints"/ckpt-*.law | tail -2 | head -1)
"$LAW" average-checkpoints "$PREV" "$C4" --out "$DIR/avg.law" > "$DIR/avg.txt" 2>&1
"$LAW" eval --checkpoint "$DIR/avg.law" --dataset "$DIR/ds" --split val_seen > "$DIR/avg-eval.txt" 2>/dev/null
check "the mean of two checkpoints is written and evaluates" \
  "grep -q 'the mean of 2 checkpoints' $DIR/avg.txt && grep -q 'TL .*SR' $DIR/avg-eval.txt"
"$LAW" average-checkpoints "$C4" "$DIR/trunc.law" --out "$DIR/bad.law" 2> "$DIR/avg-err.txt"; rc=$?
check "averaging with a damaged checkpoint is refused, naming it" \
  "[ $rc -ne 0 ] && grep -q 'trunc.law' $DIR/avg-err.txt && [ ! -e $DIR/bad.law ]"

finish train_resume_test
