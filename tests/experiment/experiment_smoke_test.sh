#!/usr/bin/env bash
# scripts/experiment-law-vs-goal.sh --preset smoke end to end (DDS domain 66):
# the dataset's encoders pretrained once, 2 seeds of goal and LAW pano through
# the service starting from them, every checkpoint evaluated on val_seen's first
# episodes and the best of them on both whole validation splits, summary.json
# naming every file, the report and its pictures; a second call with the same
# arguments redoes nothing and packs the results, from which the report comes
# out the same without the datasets; the ablation and then the R2R-like pair,
# each run by another call in another directory, merge into the same pack
# (the R2R-like call making only its own dataset); an unfinished run is resumed
# from its checkpoint, and another config in the same directory is refused.
# Usage: experiment_smoke_test.sh PATH/TO/law SRC
source "$(dirname "$0")/../cli/lib.sh"
SRC="$2"
cd "$SRC"
export LAW_NO_SETUP=1 LAW_DOMAIN=66 CYCLONEDDS_URI="file://$SRC/deploy/cyclonedds/loopback.xml"
EXP="$DIR/exp"
run() {
  calls=$((calls + 1))
  timeout 900 scripts/experiment-law-vs-goal.sh --preset smoke --out "$EXP" "$@" > "$DIR/run$calls.log" 2>&1
}
calls=0

run
rc=$?
check "the experiment completes (exit $rc)" "[ $rc -eq 0 ]"
[ $rc -eq 0 ] || { tail -n 30 "$DIR/run1.log"; exit 1; }
# Every run, every checkpoint, both splits, each a full split of per-episode results.
check "summary.json names 4 runs: every checkpoint on val_seen's first 6, the best on both whole splits" "python3 - '$EXP' <<'PY'
import json, sys, os, gzip
exp = sys.argv[1]
s = json.load(open(f'{exp}/summary.json'))
n = {sp: len(json.load(gzip.open(f'{exp}/datasets/benchmark/{sp}/{sp}.json.gz'))['episodes']) for sp in ('val_seen', 'val_unseen')}
assert sorted((r['supervision'], r['seed']) for r in s['runs']) == [('goal', 1), ('goal', 2), ('law-pano', 1), ('law-pano', 2)], s['runs']
assert os.path.getsize(f'{exp}/datasets/benchmark/encoders.law') > 0
for r in s['runs']:
    sel = r['selection']
    assert sel['split'] == 'val_seen' and sel['episodes'] == 6 and sorted(e['iteration'] for e in sel['evals']) == [1, 2], sel
    score = {}
    for e in sel['evals']:
        res = json.load(open(os.path.join(exp, e['results'])))
        assert len(res['episodes']) == 6, e['results']
        score[e['iteration']] = (round(res['summary']['success'], 9), round(res['summary']['ndtw'], 9), e['iteration'])
    best = max(score.values())[2]
    assert sel['selected_iteration'] == best, (r['name'], score, sel['selected_iteration'])
    got = sorted((e['iteration'], e['split']) for e in r['evals'])
    assert got == [(best, 'val_seen'), (best, 'val_unseen')], (r['name'], got)
    assert r['eval_wall_s'] > 0 and r['wall_s'] > 0
    for e in r['evals']:
        res = json.load(open(os.path.join(exp, e['results'])))
        assert len(res['episodes']) == n[e['split']], (e['results'], len(res['episodes']))
        assert os.path.exists(os.path.join(exp, e['checkpoint'])), e['checkpoint']
    assert json.load(open(os.path.join(exp, r['run_dir'], 'run.json')))
    cfg = open(os.path.join(exp, r['run_dir'], 'config.yaml')).read()
    assert 'supervision: ' + r['supervision'] in cfg, r['name']
    assert 'datasets/benchmark/encoders.law' in cfg and 'freeze_encoders: true' in cfg, r['name']
assert s['datasets'][0]['name'] == 'benchmark' and s['wall_s'] > 0
PY"
# The code the files were made with: this checkout's commit, noted once, named by the summary.
HEAD_COMMIT="$(git rev-parse --short HEAD 2> /dev/null || echo unknown)$(git diff --quiet HEAD 2> /dev/null || echo ' (with local changes)')"
summary_commit() { python3 -c "import json; print(json.load(open('$EXP/summary.json'))['commit'])"; }
check "the commit is noted once and named by summary.json ($(summary_commit))" \
  "[ \"\$(cat '$EXP/commits')\" = '$HEAD_COMMIT' ] && [ \"\$(summary_commit)\" = '$HEAD_COMMIT' ]"
# The learners trained through the service: each run's store holds its episodes, once.
for r in "$EXP"/runs/*/; do
  dup=$("$LAW" store stats --run-dir "$r" --json 2> /dev/null | python3 -c 'import json,sys; print(json.load(sys.stdin)["duplicates"])')
  check "$(basename "$r"): stored through the service, no duplicates ($dup)" "[ '$dup' = 0 ] && [ -s '$r/metrics/learner.jsonl' ]"
done
REPORT="$EXP/RESULTS.md"
check "the report exists and names both supervisions and splits" \
  "grep -q 'val_unseen' '$REPORT' && grep -qi 'pano' '$REPORT' && grep -qi 'goal' '$REPORT'"
pngs=$(grep -o '([^()]*\.png)' "$REPORT" | tr -d '()' | sort -u)
missing=0
for p in $pngs; do [ -s "$EXP/$p" ] && head -c 8 "$EXP/$p" | grep -q PNG || missing=$((missing + 1)); done
check "every picture the report links is a PNG beside it ($(echo $pngs | wc -w) linked, $missing missing)" \
  "[ -n '$pngs' ] && [ $missing -eq 0 ]"

# Again with the same arguments and --pack: nothing retrained or re-evaluated.
stamp=$(find "$EXP/runs" "$EXP/datasets" -name '*.law' -o -name 'val_*.json' -o -name 'ckpt-*.json' | xargs stat -c '%n %Y' | sort | md5sum)
t=$(date +%s)
run --pack "$DIR/pack" --report "$DIR/packed/RESULTS.md"
rc=$?
check "a second call redoes nothing (exit $rc, $(($(date +%s) - t)) s)" \
  "[ $rc -eq 0 ] && [ \"\$(find '$EXP/runs' '$EXP/datasets' -name '*.law' -o -name 'val_*.json' -o -name 'ckpt-*.json' | xargs stat -c '%n %Y' | sort | md5sum)\" = '$stamp' ]"
check "a call that redoes nothing notes no commit" "[ \$(wc -l < '$EXP/commits') -eq 1 ]"
# The pack: gzipped per-episode results, small, and the report regenerates from it alone.
check "the pack holds gzipped results and the derived file, under 2 MB" \
  "[ -s $DIR/pack/derived.json ] && [ \$(find $DIR/pack -name '*.json.gz' | wc -l) -ge 12 ] && [ \$(du -sk $DIR/pack | cut -f1) -lt 2048 ]"
check "the packed episodes carry no actions (the runs' results do)" \
  "grep -q '\"actions\"' \$(find '$EXP/runs' -name 'val_unseen.json' | head -1) && ! (find $DIR/pack -name '*.json.gz' -exec zcat {} + | grep -q '\"actions\"')"
mv "$EXP/datasets" "$EXP/datasets.away"
(cd "$SRC" && "$LAW" experiment-report --summary "$DIR/pack/summary.json" --out "$DIR/again.md" --images "$DIR/again-img" \
  --image-prefix images > "$DIR/again.log" 2>&1)
check "without the datasets, the report from the pack is the same" "cmp -s $DIR/packed/RESULTS.md $DIR/again.md"
mv "$EXP/datasets.away" "$EXP/datasets"

# The ablation run by another call in another directory, merged into the same pack:
# one summary and report over both calls' runs.
EXP2="$DIR/exp2"
timeout 900 scripts/experiment-law-vs-goal.sh --preset smoke --out "$EXP2" --parts ablation --seeds 1 \
  --pack "$DIR/pack" --merge --report "$DIR/merged/RESULTS.md" > "$DIR/merge.log" 2>&1
rc=$?
check "the ablation in another directory merges into the pack (exit $rc)" "[ $rc -eq 0 ]"
[ $rc -eq 0 ] || tail -n 30 "$DIR/merge.log"
check "the merged pack names both calls' 7 runs in order, their files, and both calls' wall time" "python3 - '$DIR/pack' '$EXP' '$EXP2' <<'PY'
import json, os, sys
pack, exp, exp2 = sys.argv[1:]
s = json.load(open(f'{pack}/summary.json'))
got = [(r['supervision'], r['seed']) for r in s['runs']]
assert got == [('goal', 1), ('law-pano', 1), ('law-step', 1), ('law-2', 1), ('law-4', 1), ('goal', 2), ('law-pano', 2)], got
for r in s['runs']:
    for e in r['evals'] + r['selection']['evals']:
        assert os.path.getsize(os.path.join(pack, e['results'])) > 0, e['results']
calls = [json.load(open(f'{d}/summary.json')) for d in (exp, exp2)]
assert [c['started'] for c in s['calls']] == sorted(c['started'] for c in calls), s['calls']
assert abs(s['wall_s'] - sum(c['wall_s'] for c in calls)) < 1e-6, (s['wall_s'], [c['wall_s'] for c in calls])
assert len(s['commands']) == 2 and '--merge' in s['commands'][1], s['commands']
assert {r['made_by'] for r in s['runs'] if r['supervision'].startswith('law-') and r['supervision'] != 'law-pano'} == {calls[1]['started']}
PY"
check "the merged report has the ablation's waypoint-density section" "grep -q 'LAW step' '$DIR/merged/RESULTS.md'"
mv "$EXP/datasets" "$EXP/datasets.away"
mv "$EXP2/datasets" "$EXP2/datasets.away"
(cd "$SRC" && "$LAW" experiment-report --summary "$DIR/pack/summary.json" --out "$DIR/merged-again.md" \
  --images "$DIR/merged-again-img" --image-prefix images > "$DIR/merged-again.log" 2>&1)
check "without either call's datasets, the merged report comes out the same" "cmp -s $DIR/merged/RESULTS.md $DIR/merged-again.md"
mv "$EXP/datasets.away" "$EXP/datasets"
mv "$EXP2/datasets.away" "$EXP2/datasets"
# The R2R-like pair alone, in a third directory, at seed 2 only (a seed range): it
# makes only its own dataset, and the pack keeps the benchmark dataset of the calls before.
EXP4="$DIR/exp4"
timeout 900 scripts/experiment-law-vs-goal.sh --preset smoke --out "$EXP4" --parts r2r-like --seeds 2-2 \
  --pack "$DIR/pack" --merge --report "$DIR/merged4/RESULTS.md" > "$DIR/merge4.log" 2>&1
rc=$?
check "the R2R-like pair alone merges into the pack (exit $rc), making only the R2R-like dataset" \
  "[ $rc -eq 0 ] && [ \"\$(ls '$EXP4/datasets')\" = r2r-like ]"
[ $rc -eq 0 ] || tail -n 30 "$DIR/merge4.log"
check "the pack then names both datasets and 9 runs (the R2R-like pair at seed 2)" "python3 - '$DIR/pack' <<'PY'
import json, os, sys
s = json.load(open(f'{sys.argv[1]}/summary.json'))
assert [d['name'] for d in s['datasets']] == ['benchmark', 'r2r-like'], s['datasets']
assert all(os.path.isfile(os.path.join(sys.argv[1], d['stats']['val_unseen'])) for d in s['datasets'])
r2r = sorted((r['supervision'], r['seed']) for r in s['runs'] if r['dataset'] == 'r2r-like')
assert r2r == [('goal', 2), ('law-pano', 2)], r2r
assert len(s['runs']) == 9 and len(s['commands']) == 3, (len(s['runs']), s['commands'])
PY"
check "the report merged from the three calls has the R2R-like tables" "grep -q '### r2r-like, val_unseen' '$DIR/merged4/RESULTS.md'"
# Another config is refused and leaves the pack as it was.
before=$(find "$DIR/pack" -type f | sort | xargs md5sum | md5sum)
cp -r "$EXP2" "$DIR/exp3"
sed -i "s/epochs: 1/epochs: 2/" "$DIR/exp3/config.yaml"
"$LAW" experiment-pack "$DIR/exp3" "$DIR/pack" --merge > "$DIR/refused.log" 2>&1
rc=$?
check "merging another config is refused, naming it (exit $rc), and the pack is unchanged" \
  "[ $rc -ne 0 ] && grep -q 'config.yaml differs' '$DIR/refused.log' && \
   [ \"\$(find '$DIR/pack' -type f | sort | xargs md5sum | md5sum)\" = '$before' ] && [ ! -e '$DIR/pack.new' ]"
# Packing one call's runs without --merge over a pack holding others of the experiment is refused.
"$LAW" experiment-pack "$EXP" "$DIR/pack" > "$DIR/refused2.log" 2>&1
rc=$?
check "packing over the merged pack without --merge is refused (exit $rc), naming the runs it would drop" \
  "[ $rc -ne 0 ] && grep -q '5 run(s) of this preset and config' '$DIR/refused2.log' && grep -q 'law-step' '$DIR/refused2.log' && \
   [ \"\$(find '$DIR/pack' -type f | sort | xargs md5sum | md5sum)\" = '$before' ]"

# An unfinished run (its last checkpoint and evaluations gone) is resumed.
R="$EXP/runs/benchmark-goal-s1"
rm -rf "$R/checkpoints/ckpt-000002.law" "$R/eval" "$R/select/ckpt-000002.json"
echo 0000000 >> "$EXP/commits"  # as if the last call had run another commit
run --parts main  # what the first call did, in other words
rc=$?
check "an unfinished run resumes from its checkpoint (exit $rc)" \
  "[ $rc -eq 0 ] && grep -q 'resuming run' '$R/logs/learner.log' && [ -s '$R/select/ckpt-000002.json' ] && \
   [ -s '$R/eval/ckpt-00000'\$(cat $R/selected_iteration)'/val_unseen.json' ]"
check "the call that resumed it notes its commit after the other ($(summary_commit))" \
  "[ \"\$(summary_commit)\" = '$HEAD_COMMIT, then 0000000, then $HEAD_COMMIT' ]"
check "summary.json names both calls' commands, in order, each once" "python3 - '$EXP' <<'PY'
import json, sys
c = json.load(open(f'{sys.argv[1]}/summary.json'))['commands']
first = 'scripts/experiment-law-vs-goal.sh --preset smoke --out ' + sys.argv[1]
assert c == [first, first + ' --parts main'], c
PY"

# Another config in the same directory is refused, in one line naming it.
sed -i "s/epochs: 1/epochs: 2/" "$EXP/config.yaml"
run
rc=$?
check "another config in the same directory is refused (exit $rc)" \
  "[ $rc -eq 1 ] && grep -q 'started with another config' '$DIR/run$calls.log'"
[ $fail -ne 0 ] && for f in "$DIR"/run*.log; do echo "----- $f"; tail -n 15 "$f"; done
finish experiment_smoke_test
