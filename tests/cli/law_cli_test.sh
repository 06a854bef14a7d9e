#!/usr/bin/env bash
# End-to-end check of the `law scene` commands: generate, map, render, and the
# errors a user gets for bad input. Usage: law_cli_test.sh PATH/TO/law
source "$(dirname "$0")/lib.sh"

"$LAW" scene gen --seed 12 --out "$DIR" --floors 2 > "$DIR/gen.txt"
check "gen writes glb and sidecar" "[ -s $DIR/house_12.glb ] && [ -s $DIR/house_12.semantics.json ]"
"$LAW" scene gen --seed 12 --out "$DIR/again" --floors 2 > /dev/null
check "gen is byte-identical for the same seed" "cmp -s $DIR/house_12.glb $DIR/again/house_12.glb"
"$LAW" scene map --scene "$DIR/house_12.glb" --out "$DIR/map.png" > "$DIR/map.txt"
check "map writes a PNG" "head -c 8 $DIR/map.png | od -An -tx1 | grep -q '89 50 4e 47'"
check "map builds the navmesh cache" "[ -s $DIR/house_12.navmesh ]"
check "map reports two floors" "grep -q '2 floor(s)' $DIR/map.txt"
"$LAW" scene render --scene "$DIR/house_12.glb" --out "$DIR/view.png" --width 64 --height 48 > "$DIR/render.txt"
check "render writes a PNG" "[ -s $DIR/view.png ]"
check "render reports its pose" "grep -q 'RGB | depth' $DIR/render.txt"

"$LAW" scene map --scene "$DIR/none.glb" --out "$DIR/x.png" 2> "$DIR/err1.txt"; rc=$?
check "missing scene exits non-zero" "[ $rc -ne 0 ]"
check "missing scene names the file" "grep -q 'none.glb' $DIR/err1.txt"
head -c 1000 "$DIR/house_12.glb" > "$DIR/trunc.glb"
"$LAW" scene render --scene "$DIR/trunc.glb" --out "$DIR/x.png" 2> "$DIR/err2.txt"; rc=$?
check "truncated scene exits non-zero with one error line" "[ $rc -ne 0 ] && [ \$(grep -c '^error:' $DIR/err2.txt) -eq 1 ]"
check "truncated scene says truncated" "grep -q 'truncated' $DIR/err2.txt"
"$LAW" scene render --scene "$DIR/house_12.glb" --out "$DIR/x.png" --position nan,0,0 2> "$DIR/err3.txt"; rc=$?
check "NaN position is refused" "[ $rc -ne 0 ] && grep -qi 'finite' $DIR/err3.txt"
"$LAW" scene gen --seed 1 --out "$DIR" --floors 3 2> /dev/null; rc=$?
check "floors out of range is refused" "[ $rc -ne 0 ]"

# Datasets, episodes and oracle evaluation.
"$LAW" dataset gen --out "$DIR/ds" --houses 2 --val-unseen-houses 1 --episodes-per-house 6 --val-episodes-per-house 3 --seed 3 > "$DIR/dsgen.txt" 2> "$DIR/dsgen.err"
check "dataset gen reports its splits" "grep -q 'train 12, val_seen 6, val_unseen 3 episodes' $DIR/dsgen.txt"
check "dataset gen shows progress" "grep -q 'houses/s' $DIR/dsgen.err"
check "dataset gen writes the VLN-CE layout" "[ -s $DIR/ds/train/train.json.gz ] && [ -s $DIR/ds/val_unseen/val_unseen_gt.json.gz ]"
"$LAW" dataset stats --episodes "$DIR/ds/train/train.json.gz" --gt "$DIR/ds/train/train_gt.json.gz" --json > "$DIR/stats.json"
for key in episodes scenes geodesic_mean geodesic_min geodesic_max waypoints_mean gt_locations_mean vocab_size unk_tokens; do
  check "stats --json has $key" "grep -q '\"$key\"' $DIR/stats.json"
done
check "stats counts 12 episodes in 2 scenes" "grep -q '\"episodes\":12' $DIR/stats.json && grep -q '\"scenes\":2' $DIR/stats.json"
"$LAW" dataset stats --episodes "$DIR/ds/train/train.json.gz" --gt "$DIR/ds/train/train_gt.json.gz" --scenes "$DIR/ds/scenes" --plot "$DIR/hist.png" > "$DIR/stats.txt" 2>/dev/null
check "stats draws the nDTW histogram" "grep -q 'below 0.8' $DIR/stats.txt && [ -s $DIR/hist.png ]"
EP=$(zcat "$DIR/ds/train/train.json.gz" | grep -o '"episode_id":[0-9]*' | head -1 | cut -d: -f2)
"$LAW" episode show --dataset "$DIR/ds" --split train --episode "$EP" --out "$DIR/ep.png" > /dev/null
check "episode show writes a PNG" "[ -s $DIR/ep.png ]"
"$LAW" eval-oracle --dataset "$DIR/ds" --split train --oracle law-pano --out "$DIR/res.json" > "$DIR/eval.txt" 2> /dev/null
check "eval-oracle prints the metrics table" "grep -q 'TL .*NE .*OS .*SR .*SPL .*nDTW .*SDTW .*WA' $DIR/eval.txt"
# Two sets of results paired by position: a set against itself differs by nothing; against the
# goal oracle, the difference is the two summaries' (one pair).
"$LAW" compare-results --a "$DIR/res.json" --b "$DIR/res.json" --dataset "$DIR/ds" --split train > "$DIR/cmp0.txt"
check "compare-results of a set with itself: no difference" "grep -qE '^SR +[0-9.]+ +[0-9.]+ +\+0\.000 +\[\+0\.000, \+0\.000\]' $DIR/cmp0.txt"
"$LAW" eval-oracle --dataset "$DIR/ds" --split train --oracle goal --out "$DIR/res_goal.json" > /dev/null 2>&1
"$LAW" compare-results --a "$DIR/res_goal.json" --b "$DIR/res.json" --dataset "$DIR/ds" --split train --a-label goal \
  --b-label pano > "$DIR/cmp1.txt"
check "compare-results: the difference of the summaries' means" "python3 - '$DIR' <<'PY'
import json, re, sys
d = sys.argv[1]
a, b = (json.load(open(f'{d}/{f}'))['summary']['ndtw'] for f in ('res_goal.json', 'res.json'))
line = next(l for l in open(f'{d}/cmp1.txt') if l.startswith('nDTW'))
assert abs(float(line.split()[3]) - (b - a)) < 1e-3, (line, a, b)
PY"
"$LAW" compare-results --a "$DIR/res.json" --b "$DIR/res.json" "$DIR/res.json" --dataset "$DIR/ds" --split train 2> "$DIR/cmp2.txt"
check "compare-results refuses sets of different sizes" "grep -q 'pair results files by position: 1 and 2 given' $DIR/cmp2.txt"
check "results.json has summary and episodes with positions" "grep -q '\"summary\"' $DIR/res.json && grep -q '\"positions\"' $DIR/res.json"
# One action a step (1 FORWARD, 2 LEFT, 3 RIGHT), each successful oracle episode ending with its STOP (0).
check "results.json has an action per step, STOP last" "python3 -c \"
import json, sys
for e in json.load(open('$DIR/res.json'))['episodes']:
    a = e['actions']
    assert len(a) == len(e['positions']) - 1 and 0 not in a[:-1] and set(a) <= {0, 1, 2, 3}, e['episode_id']
    assert (a[-1] == 0) == e['stopped'] and (not e['metrics']['success'] or e['stopped']), e['episode_id']
\""
# --label-shift: the share of states whose label a sideways shift changes, printed and in the summary;
# --action-noise: random moves at a share of the steps, the same for the same seed, never STOP.
"$LAW" eval-oracle --dataset "$DIR/ds" --split train --oracle law-step --label-shift 0.1 --action-noise 0.3 --seed 5 \
  --out "$DIR/shift.json" > "$DIR/shift.txt" 2> /dev/null
"$LAW" eval-oracle --dataset "$DIR/ds" --split train --oracle law-step --label-shift 0.1 --action-noise 0.3 --seed 5 \
  --out "$DIR/shift2.json" > /dev/null 2>&1
check "eval-oracle --label-shift counts the states a 0.1 m shift changes" "grep -qE '^labels that a 0.10 m shift to the left or right changes: [0-9]+ of [1-9][0-9]* states' $DIR/shift.txt && python3 -c \"
import json
s = json.load(open('$DIR/shift.json'))['summary']
assert s['label_shift_m'] > 0.099 and s['label_shift_states'] > 0 and 0 < s['label_shift_changed'] < 1 and s['action_noise'] > 0.29, s
\""
check "--action-noise: the same walks for the same seed" "python3 -c \"
import json
a, b = (json.load(open(f))['episodes'] for f in ('$DIR/shift.json', '$DIR/shift2.json'))
assert [e['actions'] for e in a] == [e['actions'] for e in b]
\""
"$LAW" eval-oracle --dataset "$DIR/ds" --split train --oracle law-x 2> "$DIR/err4.txt"; rc=$?
check "unknown oracle is refused by name" "[ $rc -ne 0 ] && grep -q \"unknown oracle 'law-x'\" $DIR/err4.txt"
head -c 300 "$DIR/ds/train/train.json.gz" > "$DIR/trunc.json.gz"
"$LAW" dataset stats --episodes "$DIR/trunc.json.gz" 2> "$DIR/err5.txt"; rc=$?
check "truncated episodes file is refused" "[ $rc -ne 0 ] && grep -q 'truncated' $DIR/err5.txt"

finish law_cli_test
