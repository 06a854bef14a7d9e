#!/usr/bin/env bash
# `law experiment-report` end to end, without training: oracles stand in for
# trained agents (goal seed 1 = the goal oracle, seed 2 = LAW #2; LAW pano seed
# 1 = the law-pano oracle, seed 2 = law-step; one LAW #4 run), a summary.json
# written here, and checks of what could be wrong against numbers python3
# computes from the same results files: a mean ± t interval over seeds, episode
# counts, paired differences and the exact sign test, LAW oracle strays, the
# service's throughput; PNGs that are PNGs; the sections that say what is
# missing; and one error line naming the file or field for bad input.
# Usage: experiment_report_test.sh PATH/TO/law
source "$(dirname "$0")/lib.sh"
is_png() { [ "$(head -c 8 "$1" | od -An -tx1 | tr -d ' ')" = 89504e470d0a1a0a ]; }

E="$DIR/exp"
mkdir -p "$E/res"
"$LAW" dataset gen --out "$E/D" --houses 2 --val-unseen-houses 1 --episodes-per-house 4 --val-episodes-per-house 3 \
  --seed 4 --two-floor-every 0 > /dev/null 2>&1
check "dataset gen" "[ -f $E/D/val_unseen/val_unseen.json.gz ]"
for o in goal law-2 law-pano law-step law-4; do
  for s in val_seen val_unseen; do
    "$LAW" eval-oracle --dataset "$E/D" --split $s --oracle $o --out "$E/res/$o-$s.json" --threads 2 > /dev/null 2>&1
  done
done
check "oracle results" "[ \$(ls $E/res | wc -l) -eq 10 ]"
# The LAW #4 run's episodes end three ways: a success, one that passed the goal, one off the route without STOP.
python3 - "$E/res/law-4-val_unseen.json" <<'EOF'
import json, sys
r = json.load(open(sys.argv[1]))
e = r["episodes"]
assert len(e) == 3 and all(x["metrics"]["route_distance"] is not None for x in e)
e[1]["metrics"].update(success=False, os=True)
e[2]["metrics"].update(success=False, os=False, route_distance=4.0, route_progress=0.25)
e[2]["stopped"] = False
json.dump(r, open(sys.argv[1], "w"))
EOF
"$LAW" dataset stats --episodes "$E/D/val_unseen/val_unseen.json.gz" --gt "$E/D/val_unseen/val_unseen_gt.json.gz" \
  --scenes "$E/D/scenes" --json > "$E/stats-val_unseen.json" 2> /dev/null
check "dataset stats" "grep -q ndtw_below_0_8 $E/stats-val_unseen.json"

for r in goal/1 goal/2 pano/1 pano/2 law4/1; do mkdir -p "$E/runs/$r"; done
printf '{"iteration":0,"loss":1.5,"collected":10,"collect_seconds":5,"dataset":10,"train_seconds":0.2,"checkpoint_seconds":0.1,"drain_seconds":0}\n{"iteration":1,"loss":1.1,"collected":10,"collect_seconds":4,"dataset":20,"train_seconds":0.3}\n' > "$E/runs/goal/1/train_log.jsonl"
printf '{"iteration":0,"loss":1.4}\n{"iteration":1,"loss":1.0}\n' > "$E/runs/goal/2/train_log.jsonl"
printf '{"iteration":0,"loss":1.6}\n{"iteration":1,"loss":0.9}\n' > "$E/runs/pano/1/train_log.jsonl"
mkdir -p "$E/runs/pano/2/metrics"
cat > "$E/runs/pano/2/metrics/learner.jsonl" <<'EOF'
{"t":1,"phase":"collect","ingest_trajectories_per_s":0,"ingest_steps_per_s":0,"stored":0}
{"t":2,"phase":"collect","ingest_trajectories_per_s":2,"ingest_steps_per_s":100,"stored":2}
{"t":3,"phase":"train","ingest_trajectories_per_s":0,"ingest_steps_per_s":0,"stored":4}
{"t":4,"phase":"collect","ingest_trajectories_per_s":4,"ingest_steps_per_s":200,"stored":8}
EOF
echo "dagger: {iterations: 2}" > "$E/config.yaml"
ev() { echo "{\"checkpoint\":\"ckpt-$2.law\",\"iteration\":$2,\"split\":\"$3\",\"results\":\"res/$1-$3.json\"}"; }
run() {  # run NAME SUPERVISION SEED DIR EVALS...
  local name=$1 sup=$2 seed=$3 dir=$4
  shift 4
  echo "{\"name\":\"$name\",\"dataset\":\"benchmark\",\"supervision\":\"$sup\",\"seed\":$seed,\"run_dir\":\"runs/$dir\",\"wall_s\":$((seed + 9)),\"eval_wall_s\":2,\"evals\":[$(IFS=,; echo "$*")]}"
}
RUNS=(
  "$(run goal/1 goal 1 goal/1 "$(ev law-4 1 val_unseen)" "$(ev goal 2 val_unseen)" "$(ev goal 2 val_seen)")"
  "$(run goal/2 goal 2 goal/2 "$(ev law-2 2 val_unseen)" "$(ev law-2 2 val_seen)")"
  "$(run pano/1 law-pano 1 pano/1 "$(ev law-pano 2 val_unseen)" "$(ev law-pano 2 val_seen)")"
  "$(run pano/2 law-pano 2 pano/2 "$(ev law-step 2 val_unseen)" "$(ev law-step 2 val_seen)")"
  "$(run law4/1 law-4 1 law4/1 "$(ev law-4 2 val_unseen)")"
)
summary() {  # summary FILE RUN...
  local file=$1
  shift
  cat > "$file" <<EOF
{"experiment":"law-vs-goal","preset":"test","commit":"abc123","started":"2026-12-14T18:00:00Z","wall_s":75.5,
 "host":{"cores":2,"cpu":"test cpu"},"commands":["scripts/experiment-law-vs-goal.sh --preset test"],"config":"config.yaml",
 "datasets":[
  {"name":"benchmark","dir":"D","gen_command":"law dataset gen --out D","description":"the tiny test dataset",
   "stats":{"val_unseen":"stats-val_unseen.json"},"oracles":[{"oracle":"goal","split":"val_unseen","results":"res/goal-val_unseen.json"}]},
  {"name":"r2r-like","dir":"D","oracles":[{"oracle":"law-pano","split":"val_seen","results":"res/law-pano-val_seen.json"},
                                         {"oracle":"law-step","split":"val_unseen","results":"res/goal-val_unseen.json"}]}],
 "runs":[$(IFS=,; echo "$*")]}
EOF
}
summary "$E/summary.json" "${RUNS[@]}"

"$LAW" experiment-report --summary "$E/summary.json" --out "$E/RESULTS.md" --images "$E/img" --min-bin-episodes 1 \
  --resamples 2000 > "$DIR/out.txt" 2> "$DIR/err.txt"
check "experiment-report exits 0" "[ $? -eq 0 ] && grep -q '^wrote $E/RESULTS.md' $DIR/out.txt"
R="$E/RESULTS.md"
for f in binned-benchmark-sr binned-benchmark-ndtw curves-benchmark-loss curves-benchmark-checkpoints-sr \
         curves-benchmark-checkpoints-ndtw; do
  check "$f.png is a PNG and linked under the default prefix" "is_png $E/img/$f.png && grep -qF '](images/results/$f.png)' $R"
done
check "three example maps (val_unseen has 3 episodes), each a PNG and named in the report" \
  "[ \$(ls $E/img/example-benchmark-*.png | wc -l) -eq 3 ] && ( for f in $E/img/example-*.png; do is_png \$f || exit 1; \
   id=\${f##*-}; grep -q \"^#### Episode \${id%.png} \" $R || exit 1; done )"
check "each example lists its sub-instructions as followed or missed by each agent" \
  "grep -qE '^\| 1 \| [0-9]+→[0-9]+ \| .* \| (followed|missed) \| (followed|missed) \|$' $R"
for s in 1 2 3 4 5 6 7 8 9; do check "section $s is there" "grep -q '^## $s\. ' $R"; done

# Numbers python3 computes from the results files.
python3 - "$E/res" "$R" > "$DIR/py.txt" 2>&1 <<'EOF'
import json, math, sys
res, report = sys.argv[1], open(sys.argv[2]).read()
load = lambda n: json.load(open(f"{res}/{n}.json"))["episodes"]
def section(title):
    return report.split(f"### {title}\n", 1)[1].split("\n### ", 1)[0].split("\n## ", 1)[0]
def row(text, start):
    return [c.strip() for c in next(l for l in text.splitlines() if l.startswith(start)).split("|")[1:-1]]
ok = True
def expect(name, got, want):
    global ok
    print(("ok: " if got == want else "FAILED: ") + f"{name}: report {got!r}, python {want!r}")
    ok &= got == want
# Main table, val_unseen, goal: nDTW mean over the two seeds ± t_{0.975,1} * sd / sqrt(2).
m = [sum(e["metrics"]["ndtw"] for e in load(n)) / len(load(n)) for n in ("goal-val_unseen", "law-2-val_unseen")]
half = 12.706204736174696 * abs(m[0] - m[1]) / 2
cells = row(section("benchmark, val_unseen"), "| goal | ours")
expect("goal val_unseen nDTW mean ± 95% t interval", cells[10], f"{(m[0] + m[1]) / 2:.3f} ± {half:.3f}")
expect("goal val_unseen episodes", cells[3], str(len(load("goal-val_unseen"))))
expect("goal val_seen episodes", row(section("benchmark, val_seen"), "| goal | ours")[3], str(len(load("goal-val_seen"))))
# Paired comparison, val_unseen: per-episode LAW pano - goal averaged over seeds.
pairs = [("goal-val_unseen", "law-pano-val_unseen"), ("law-2-val_unseen", "law-step-val_unseen")]
ids = sorted(e["episode_id"] for e in load("goal-val_unseen"))
def diff(metric):
    d = {i: 0.0 for i in ids}
    for g, p in pairs:
        gm = {e["episode_id"]: e["metrics"][metric] for e in load(g)}
        for e in load(p): d[e["episode_id"]] += (e["metrics"][metric] - gm[e["episode_id"]]) / len(pairs)
    return list(d.values())
paired = report.split("## 4.", 1)[1].split("## 5.", 1)[0].split("### benchmark, val_unseen\n", 1)[1]
wa = diff("wa")
expect("paired WA difference", row(paired, "| WA (primary) |")[3], f"{sum(wa) / len(wa):+.3f}")
# The t interval over the two seeds' mean WA differences: mean ± t_{0.975,1} |d1 - d2| / 2.
def seed_diff(g, p, metric):
    gm = {e["episode_id"]: e["metrics"][metric] for e in load(g)}
    v = [e["metrics"][metric] - gm[e["episode_id"]] for e in load(p)]
    return sum(v) / len(v)
d1, d2 = (seed_diff(g, p, "wa") for g, p in pairs)
half = 12.706204736174696 * abs(d1 - d2) / 2
expect("WA t interval over seeds", row(paired, "| WA (primary) |")[7], f"[{(d1 + d2) / 2 - half:+.3f}, {(d1 + d2) / 2 + half:+.3f}]")
# Holm over every secondary row of section 4 (from their printed p's, so to the rounding).
sec = [l for l in report.split("## 4.", 1)[1].split("## 5.", 1)[0].splitlines()
       if l.startswith("| ") and l.split("|")[1].strip() in ("SR", "SPL", "nDTW", "SDTW", "WA")]
num = lambda c: float(c.replace("≤", "").strip())
praw = [num(l.split("|")[6]) for l in sec]
pholm = [num(l.split("|")[7]) for l in sec]
order = sorted(range(len(praw)), key=lambda i: praw[i])
want, run_max = [0.0] * len(praw), 0.0
for j, i in enumerate(order):
    run_max = max(run_max, min(1.0, (len(praw) - j) * praw[i]))
    want[i] = run_max
expect(f"Holm over the {len(sec)} secondary rows", len(sec) > 0 and all(abs(a - b) < 2e-3 for a, b in zip(pholm, want)), True)
nd = diff("ndtw")
pos, neg = sum(x > 0 for x in nd), sum(x < 0 for x in nd)
n, k = pos + neg, min(pos, neg)
p = min(1.0, 2 * sum(math.comb(n, i) for i in range(k + 1)) / 2 ** n)
expect("nDTW sign test", row(paired, "| nDTW (ties dropped) |")[1:5], [str(pos), str(neg), str(len(nd) - n), f"{p:.4g}"])
# LAW oracle strays on the R2R-like dataset: not success, or nDTW < 0.85 (the goal
# oracle's results stand in for a law-step oracle that strays).
for oracle, split, file in (("law-pano", "val_seen", "law-pano-val_seen"), ("law-step", "val_unseen", "goal-val_unseen")):
    eps = load(file)
    strays = sum(1 for e in eps if not e["metrics"]["success"] or e["metrics"]["ndtw"] < 0.85)
    text = f"{oracle} on {split}: {strays} of {len(eps)} episodes"
    expect(f"strays of {oracle} ({strays})", text in report, True)
# How the episodes end: the shares of each run's final eval; mean over seeds ± t for two.
def ends(name):
    eps = load(name)
    fails = [e for e in eps if not e["metrics"]["success"]]
    off = lambda e: not e["metrics"]["os"] and e["metrics"]["route_distance"] >= 3.0
    c = [sum(e["metrics"]["success"] for e in eps), sum(e["metrics"]["os"] for e in fails),
         sum(not e["metrics"]["os"] and not off(e) for e in fails), sum(off(e) for e in fails),
         sum(not e["stopped"] for e in eps)]
    return [x / len(eps) for x in c] + [sum(e["metrics"]["route_progress"] for e in fails) / len(fails) if fails else None]
ends_md = section("How the episodes end")
expect("LAW #4 val_unseen: how its episodes end", row(ends_md, "| val_unseen | LAW #4 |")[2:],
       ["1"] + [f"{v:.3f}" if v is not None else "—" for v in ends("law-4-val_unseen")])
a, b = ends("goal-val_unseen"), ends("law-2-val_unseen")
t2 = lambda i: f"{(a[i] + b[i]) / 2:.3f} ± {12.706204736174696 * abs(a[i] - b[i]) / 2:.3f}"
goal = row(ends_md, "| val_unseen | goal |")
expect("goal val_unseen: seeds, SR and no STOP over two seeds", [goal[2], goal[3], goal[7]], ["2", t2(0), t2(4)])
# Training curves, no STOP by checkpoint iteration (val_unseen: these runs chose none): goal's
# iteration 1 is seed 1's alone (the doctored LAW #4 results), iteration 2 the mean of both seeds.
no_stop = lambda name: sum(not e["stopped"] for e in load(name)) / len(load(name))
curves = report.split("## 7. Training curves", 1)[1].split("\n### ", 2)[1]
expect("goal's no STOP by checkpoint iteration", row(curves, "| goal |")[5],
       f"1: {no_stop('law-4-val_unseen'):.3f} (1 of 2 seeds), "
       f"2: {(no_stop('goal-val_unseen') + no_stop('law-2-val_unseen')) / 2:.3f}")
# Dataset sizes and the share below 0.8 from the stats file.
st = json.load(open(f"{res}/../stats-val_unseen.json"))
k, n = st["ndtw_below_0_8"], sum(st["ndtw_shortest_step_histogram"])
expect("val_unseen size and nDTW < 0.8 from the stats",
       row(section("benchmark"), "| val_unseen |")[1:3], [str(st["episodes"]), f"{100 * k / n:.1f}% ({k} of {n})"])
sys.exit(0 if ok else 1)
EOF
rc=$?
check "numbers match python3's ($(grep -c '^ok' $DIR/py.txt) ok)" "[ $rc -eq 0 ]"
grep FAILED "$DIR/py.txt"
check "throughput from the learner's metrics (collect phase from the first trajectory)" \
  "grep -q '^| pano/2 | .* | 3.00 | 150.0 | 8 | metrics/learner.jsonl |$' $R"
check "throughput of a law train run from its train log (20 episodes in 9 s)" "grep -q '^| goal/1 | .* | 2.22 | — | 20 | train_log.jsonl |$' $R"
check "the config is quoted" "grep -qx 'dagger: {iterations: 2}' $R"
check "the paper's Table 1 numbers are beside ours" "grep -qE '^\| LAW pano \| paper \| \| \| \| 8.89 \| 6.83 \| 0.44 \| 0.35 \| 0.31 \| 0.54 \| 0.29 \| 0.47 \|$' $R"
check "a dataset without runs says so" "grep -q 'No comparison: r2r-like has no goal or LAW pano runs' $R"
check "the ablation lists LAW #4 with one seed" "grep -qE '^\| #4 \| ours \| [0-9.]+m \| 1 seed \| 3 \|' $R"
check "the ablation names what was not run" "grep -q 'Not run here (in the paper): #2, #15, step' $R"
check "the time split: start-up = wall - collection - waiting - training - checkpoints; evaluation 2 of 12 s" \
  "grep -qF '| goal/1 | 10.0 s | 0.4 s | 9.0 s | 0.0 s | 0.5 s | 0.1 s | 2.0 s | 17% |' $R"
check "a run without times in its train log says so" "grep -qF '| goal/2 | 11.0 s | no train log with times |' $R"
check "the primary comparisons are read first" "grep -qE '^\*\*Primary comparisons\*\* \(benchmark val_unseen, LAW pano − goal\): SR: ' $R"
check "the reading is generated" "grep -qE 'comparisons are outside noise|No difference between LAW pano and goal is outside noise' $R"

# One seed only, no ablation runs, no R2R-like dataset, another image prefix.
summary "$E/one.json" "${RUNS[0]}" "${RUNS[2]}"
sed -i 's/"name":"r2r-like"/"name":"other"/' "$E/one.json"
"$LAW" experiment-report --summary "$E/one.json" --out "$E/ONE.md" --images "$E/img1" --image-prefix pics \
  --examples 1 --resamples 500 > /dev/null 2>&1
check "one seed: the report is written" "[ $? -eq 0 ] && [ -f $E/ONE.md ]"
check "one seed: '1 seed' and no interval" "grep -qE '^\| goal \| ours \| 1 seed \| 3 \| 2 \| [0-9.]+ \| [0-9.]+ \| [0-9.]+ \|' $E/ONE.md"
check "one example map under --image-prefix" "[ \$(ls $E/img1/example-*.png | wc -l) -eq 1 ] && grep -q '](pics/example-benchmark-' $E/ONE.md"
check "no R2R-like dataset: said" "grep -q 'No dataset of this experiment is R2R-like' $E/ONE.md"
check "no ablation runs: said" "grep -q 'There are no ablation runs' $E/ONE.md"
check "bins merged to hold 20 episodes: one bin" "grep -qE '^\| \[0.00, 1.00\] \| 3 \|' $E/ONE.md"

# With a LAW step run (seed 1: LAW #2's oracle results stand in), LAW step against
# 80% of LAW pano (seed 1: the law-pano oracle) on val_unseen, from the same files.
summary "$E/step.json" "${RUNS[@]}" "$(run step/1 law-step 1 law4/1 "$(ev law-2 2 val_unseen)")"
"$LAW" experiment-report --summary "$E/step.json" --out "$E/STEP.md" --images "$E/img7" --resamples 500 > /dev/null 2>&1
check "a LAW step run: the report is written" "[ $? -eq 0 ] && [ -f $E/STEP.md ]"
python3 - "$E/res" "$E/STEP.md" > "$DIR/py-step.txt" 2>&1 <<'PY'
import json, sys
res, report = sys.argv[1], open(sys.argv[2]).read()
sr = lambda n: [float(e["metrics"]["success"]) for e in json.load(open(f"{res}/{n}.json"))["episodes"]]
step, pano = sr("law-2-val_unseen"), sr("law-pano-val_unseen")
s, p = sum(step) / len(step), sum(pano) / len(pano)
c = sum(a - 0.8 * b for a, b in zip(step, pano)) / len(step)
want = (f"**LAW step against LAW pano** (benchmark val_unseen, seeds 1, {len(step)} episodes in 1 houses): "
        f"SR {s:.3f} against {p:.3f}, a ratio of {s / p:.2f}. The contrast step − 0.8 × pano is {c:+.3f}")
line = next((l for l in report.splitlines() if l.startswith("**LAW step against")), "")
print(line)
assert line.startswith(want), want
if c > 0 and min(step) == max(step) and min(pano) == max(pano):  # every resample gives c: the reading is fixed
    assert line.endswith("LAW step reaches 80% of LAW pano's SR, outside noise."), line
PY
check "LAW step against 80% of LAW pano: SRs, ratio and contrast as python3 computes them" "[ $? -eq 0 ]"
cat "$DIR/py-step.txt"

# A dataset whose scenes are not here (as real R2R without Matterport3D): no figure, no maps, no failure.
mkdir -p "$E/Dn"
cp -r "$E/D/val_seen" "$E/D/val_unseen" "$E/Dn/"
sed 's/"dir":"D","gen_command"/"dir":"Dn","gen_command"/' "$E/summary.json" > "$E/noscenes.json"
"$LAW" experiment-report --summary "$E/noscenes.json" --out "$E/NS.md" --images "$E/img2" --resamples 500 \
  > /dev/null 2> "$DIR/err.txt"
check "no scenes: the report is written" "[ $? -eq 0 ] && [ -f $E/NS.md ]"
check "no scenes: the binned figure says why it is missing" "grep -q '^No figure: .*scenes' $E/NS.md"
check "no scenes: the examples say why they have no map" "grep -q '^No map: .*scenes' $E/NS.md"

# A run whose checkpoint was chosen on another split reports that one: goal
# seed 1 chose iteration 1 (law-4's results), not its highest (2).
SEL=$(run goal/1 goal 1 goal/1 "$(ev law-4 1 val_unseen)" "$(ev goal 2 val_unseen)" "$(ev goal 2 val_seen)" | \
  sed 's|,"evals":|,"selection":{"split":"val_seen","episodes":3,"evals":[{"iteration":1,"results":"res/law-4-val_seen.json"},{"iteration":2,"results":"res/goal-val_seen.json"}],"selected_iteration":1},"evals":|')
summary "$E/sel.json" "$SEL" "${RUNS[2]}"
"$LAW" experiment-report --summary "$E/sel.json" --out "$E/SEL.md" --images "$E/img3" --resamples 500 > /dev/null 2>&1
check "selected checkpoint: reported instead of the highest" \
  "grep -qE '^\| goal \| ours \| 1 seed \| 3 \| 1 \| ' $E/SEL.md && grep -q 'seed 1: 1' $E/SEL.md"
check "selected checkpoint: the curves are of the selection split" "grep -q 'val_seen (first 3) SR by checkpoint' $E/SEL.md"
SEL2=$(echo "$SEL" | sed 's/"selected_iteration":1/"selected_iteration":7/')
summary "$E/bad6.json" "$SEL2" "${RUNS[2]}"

# The compact copy: without the dataset's splits and scenes, what the report
# took from them comes from the derived file, and the Markdown is the same.
mkdir -p "$E/Dstats"
cp -r "$E/D" "$E/Dfull"
sed 's/"dir":"D","gen_command"/"dir":"Dstats","data_dir":"Dfull","gen_command"/; s/"dir":"D","oracles"/"dir":"Dstats","data_dir":"Dfull","oracles"/; s/^ "datasets":\[/ "derived":"derived.json","datasets":[/' \
  "$E/summary.json" > "$E/pack.json"
"$LAW" experiment-report --summary "$E/pack.json" --out "$E/P1.md" --images "$E/img4" --min-bin-episodes 1 \
  --resamples 2000 --write-derived "$E/derived.json" > /dev/null 2>&1
check "with the dataset: the report and its derived file" "[ \$? -eq 0 ] && grep -q shortest_ndtw $E/derived.json"
mv "$E/Dfull" "$E/Dgone"
"$LAW" experiment-report --summary "$E/pack.json" --out "$E/P2.md" --images "$E/img5" --min-bin-episodes 1 \
  --resamples 2000 > /dev/null 2>&1
check "without it: the same Markdown from the derived file" "[ \$? -eq 0 ] && cmp -s $E/P1.md $E/P2.md && grep -q '^#### Episode ' $E/P2.md"
check "without it and without the derived file: said, not guessed" \
  "mv $E/derived.json $E/derived.off && $LAW experiment-report --summary $E/pack.json --out $E/P3.md --images $E/img6 \
   --resamples 500 > /dev/null 2>&1 && grep -q '^No examples: ' $E/P3.md && ! cmp -s $E/P1.md $E/P3.md"
mv "$E/Dgone" "$E/Dfull"

# Bad input: exit 1, one error line naming the file or field, no report.
one_error() {  # NAME PATTERN SUMMARY
  rm -f "$DIR/bad.md"
  "$LAW" experiment-report --summary "$3" --out "$DIR/bad.md" --images "$DIR/badimg" > "$DIR/out.txt" 2> "$DIR/err.txt"
  local rc=$?
  check "$1" "[ $rc -eq 1 ] && [ \$(grep -c . $DIR/err.txt) -eq 1 ] && grep -q -- \"^error: .*$2\" $DIR/err.txt && [ ! -e $DIR/bad.md ]"
}
sed 's|res/law-step-val_seen.json|res/missing.json|' "$E/summary.json" > "$E/bad1.json"
one_error "a missing results file is named" "$E/res/missing.json: no such file (named by $E/bad1.json runs\[3\].evals\[1\].results)" "$E/bad1.json"
sed 's|"seed":2,|"seed":"two",|' "$E/summary.json" > "$E/bad2.json"
one_error "a field of the wrong type is named" "runs\[1\].seed: expected an integer, got .two." "$E/bad2.json"
summary "$E/bad3.json" "${RUNS[0]}" "$(run law4/1 law-4 1 law4/1)"
one_error "a run with no evals" "runs\[1\].evals: run 'law4/1' has no evals" "$E/bad3.json"
summary "$E/bad4.json" "${RUNS[0]}" "$(run pano/1 law-pano 1 pano/1 "$(ev law-pano 2 val_seen)" "$(ev law-pano-seen-as-unseen 2 val_unseen)")"
cp "$E/res/law-pano-val_seen.json" "$E/res/law-pano-seen-as-unseen-val_unseen.json"
one_error "paired runs with different episodes name both files" \
  "seed 1 hold different episodes: $E/res/goal-val_unseen.json (3 episodes) and $E/res/law-pano-seen-as-unseen-val_unseen.json (6 episodes)" "$E/bad4.json"
one_error "a selected iteration without its eval" "selection.selected_iteration: run 'goal/1' has no eval of iteration 7" "$E/bad6.json"
echo '{"datasets": [' > "$E/bad5.json"
one_error "a summary that is not JSON" "$E/bad5.json: not valid JSON" "$E/bad5.json"
finish experiment_report_test
