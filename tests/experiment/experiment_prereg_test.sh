#!/usr/bin/env bash
# scripts/experiment-law-vs-goal.sh --preregistration with the smoke preset (DDS
# domain 67), in a git repository of its own holding the scripts and configs:
# a pre-registration that is not committed is refused; committed, the runs it
# registers train, the benchmark dataset gets the test split it names (houses
# of their own), every run's checkpoint chosen on val_seen is evaluated on it,
# each evaluation noted as a look before it ran; a second call redoes nothing
# and adds no look, and packs the registration, the looks and every episode's
# path; a run it does not register (another seed) and another config are refused.
# Usage: experiment_prereg_test.sh PATH/TO/law SRC
source "$(dirname "$0")/../cli/lib.sh"
SRC="$2"
export LAW_NO_SETUP=1 LAW_DOMAIN=67 CYCLONEDDS_URI="file://$SRC/deploy/cyclonedds/loopback.xml"
REPO="$DIR/repo"
mkdir -p "$REPO/build"
cp -r "$SRC/scripts" "$SRC/configs" "$SRC/deploy" "$REPO/"
ln -s "$(cd "$(dirname "$LAW")" && pwd)" "$REPO/build/bin"
ln -s "$SRC/../shared" "$DIR/shared"  # the configs' ../shared/data, from the repository's parent
cd "$REPO"
git init -q . && git config user.email t@t && git config user.name t
git add scripts configs deploy && git commit -q -m code
REG_COMMIT=$(git rev-parse --short HEAD)
EXP="$DIR/exp"
PREREG=docs/preregistration.json
mkdir -p docs
python3 - "$PREREG" "$REG_COMMIT" <<'PY'
import json, sys
settings = [l for l in open("configs/experiment/smoke.yaml").read().splitlines() if l.strip() and not l.lstrip().startswith("#")]
json.dump({"experiment": "law-vs-goal", "registered": "2026-12-24", "commit": sys.argv[2], "preset": "smoke",
           "config": "configs/experiment/smoke.yaml", "config_settings": settings, "seeds": {"main": [1, 2]},
           "test_split": {"dataset": "benchmark", "houses": 2, "episodes_per_house": 3, "test_seed": 5},
           "selection": {"split": "val_seen", "episodes": 6},
           "analysis": {"a": "goal", "b": "law-pano", "primary_metrics": ["success", "ndtw", "waypoint_accuracy"],
                        "alpha": 0.05, "resamples": 1000, "bootstrap_seed": 1},
           "power": {"sr_difference": 0.5}}, open(sys.argv[1], "w"), indent=1)
PY
calls=0
run() {
  calls=$((calls + 1))
  timeout 900 scripts/experiment-law-vs-goal.sh --preset smoke --out "$EXP" "$@" > "$DIR/run$calls.log" 2>&1
}

run --preregistration $PREREG
rc=$?
check "an uncommitted pre-registration is refused (exit $rc)" \
  "[ $rc -ne 0 ] && grep -q 'is not committed as it is' $DIR/run$calls.log && [ ! -e $EXP/test_looks.jsonl ]"
git add docs && git commit -q -m prereg
run --preregistration $PREREG
rc=$?
check "the pre-registered experiment completes (exit $rc)" "[ $rc -eq 0 ]"
[ $rc -eq 0 ] || { tail -n 30 "$DIR/run$calls.log"; exit 1; }
check "the test split has houses of its own, none in another split" "python3 - '$EXP' <<'PY'
import gzip, json, sys
d = sys.argv[1] + '/datasets/benchmark'
scenes = {sp: {e['scene_id'] for e in json.load(gzip.open(f'{d}/{sp}/{sp}.json.gz'))['episodes']}
          for sp in ('train', 'val_seen', 'val_unseen', 'test')}
assert scenes['test'] == {f'procedural/test_house_{5000 + k}/test_house_{5000 + k}.glb' for k in range(2)}, scenes['test']
assert not scenes['test'] & (scenes['train'] | scenes['val_seen'] | scenes['val_unseen'])
assert json.load(open(f'{d}/generation.json'))['test']['test_seed'] == 5
PY"
check "every registered run's chosen checkpoint was evaluated on the test split, each a look noted first" "python3 - '$EXP' '$REG_COMMIT' <<'PY'
import json, os, sys
exp, reg = sys.argv[1:]
s = json.load(open(f'{exp}/summary.json'))
looks = [json.loads(l) for l in open(f'{exp}/test_looks.jsonl')]
assert [l['look'] for l in looks] == [1, 2, 3, 4], looks
assert sorted(l['run'] for l in looks) == sorted(f'benchmark/{s}/seed{k}' for s in ('goal', 'law-pano') for k in (1, 2))
for r in s['runs']:
    test = [e for e in r['evals'] if e['split'] == 'test']
    assert len(test) == 1 and test[0]['iteration'] == r['selection']['selected_iteration'], r['name']
    assert len(json.load(open(os.path.join(exp, test[0]['results'])))['episodes']) == 6
    look = next(l for l in looks if l['run'] == r['name'])
    assert look['iteration'] == test[0]['iteration'] and look['registered_commit'] == reg and look['code_as_registered'] is True, look
assert s['preregistration'] == 'preregistration.json' and s['test_looks'] == 'test_looks.jsonl'
assert s['datasets'][0]['oracle_settings'] == {'stop_radius': 0.5, 'lookahead': 0.5}, s['datasets'][0]
PY"
run --preregistration $PREREG --pack "$DIR/pack"
rc=$?
check "a second call redoes nothing, adds no look, and packs (exit $rc)" \
  "[ $rc -eq 0 ] && [ \$(wc -l < $EXP/test_looks.jsonl) -eq 4 ] && ! grep -q 'law dataset gen\|run [0-9]/4 .*: [1-9][0-9] s' $DIR/run$calls.log"
check "the pack holds the registration, the looks and every episode's path" "python3 - '$DIR/pack' <<'PY'
import gzip, json, os, sys
pack = sys.argv[1]
s = json.load(open(f'{pack}/summary.json'))
assert s['positions'] == 'path_mm' and os.path.exists(f'{pack}/preregistration.json')
assert len(open(f'{pack}/test_looks.jsonl').read().splitlines()) == 4
files = [e['results'] for r in s['runs'] for e in r['evals'] + r['selection']['evals']]
for f in files:
    for e in json.load(gzip.open(os.path.join(pack, f)))['episodes']:
        assert 'positions' not in e and len(e['path_mm']) % 3 == 0 and e['path_mm'], (f, e['episode_id'])
PY"
run --preregistration $PREREG --seeds 3
rc=$?
check "a run the registration does not name is refused (exit $rc)" \
  "[ $rc -ne 0 ] && grep -q 'run benchmark/goal/seed3 is not registered' $DIR/run$calls.log && [ \$(wc -l < $EXP/test_looks.jsonl) -eq 4 ]"
sed -i 's/update_size: 6/update_size: 7/' configs/experiment/smoke.yaml
run --preregistration $PREREG --out "$DIR/exp2"
rc=$?
check "another config is refused (exit $rc)" \
  "[ $rc -ne 0 ] && grep -q 'config setting' $DIR/run$calls.log && [ ! -e $DIR/exp2/test_looks.jsonl ]"
finish experiment_prereg_test
