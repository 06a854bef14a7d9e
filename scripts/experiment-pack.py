#!/usr/bin/env python3
"""experiment-pack.py OUT PACK [--merge]: the compact copy of an experiment the repository keeps.

Per-episode results gzipped without actions, each episode's positions as the
path its nDTW was computed on ("path_mm": the positions with every repeat of the
one before left out, as the metric leaves them out, at 1 mm, the first point
then each point's difference from the one before, x y z in turn), train logs,
the learner's collect-phase throughput, the datasets' statistics, a
pre-registered experiment's registration and test-split looks, and a
summary.json naming them. `law experiment-report
--summary PACK/summary.json --write-derived PACK/derived.json` writes the report
from it, and what it computes from the datasets (their splits and scenes, which
stay outside) goes to PACK/derived.json, read in their place when they are not
there.

--merge keeps what PACK already holds of the same experiment (the same preset
and config) that OUT does not: its runs and datasets, its derived file, its
commits, wall time and commands. So the parts of one experiment can be run in
separate calls, even on separate machines (each with its own OUT), into one
pack: OUT's runs replace the pack's runs of the same name. Without --merge the
pack is written anew, unless that would drop runs it holds of the same preset and
config (then it refuses: pass --merge, or remove the pack).
"""
import gzip
import json
import os
import shutil
import sys


def settings(path):
    """A config's settings: its lines without comments and blank lines."""
    return [l for l in open(path).read().splitlines() if l.strip() and not l.lstrip().startswith("#")]


def run_order(r):
    """Seed by seed, in the script's order of parts (main, ablation, r2r-like)."""
    order = [("benchmark", "goal"), ("benchmark", "law-pano"), ("benchmark", "law-step"), ("benchmark", "law-2"),
             ("benchmark", "law-4"), ("r2r-like", "goal"), ("r2r-like", "law-pano")]
    key = (r["dataset"], r["supervision"])
    return (r["seed"], order.index(key) if key in order else len(order), r["name"])


def main(argv):
    if len(argv) not in (3, 4) or (len(argv) == 4 and argv[3] != "--merge"):
        sys.exit("usage: experiment-pack.py OUT PACK [--merge]")
    out, pack, merge = argv[1], argv[2], len(argv) == 4
    s = json.load(open(os.path.join(out, "summary.json")))

    final = pack.rstrip("/")
    old_runs, old_datasets, old = [], [], None
    if os.path.exists(os.path.join(final, "summary.json")):
        old = json.load(open(os.path.join(final, "summary.json")))
        same_preset = (old.get("experiment"), old.get("preset")) == (s["experiment"], s["preset"])
        same_config = os.path.exists(os.path.join(final, "config.yaml")) and settings(
            os.path.join(final, "config.yaml")) == settings(os.path.join(out, s["config"]))
        if not merge:
            dropped = sorted({r["name"] for r in old.get("runs", [])} - {r["name"] for r in s["runs"]})
            if same_preset and same_config and dropped:
                sys.exit(f"experiment-pack: {final} holds {len(dropped)} run(s) of this preset and config that {out} "
                         f"does not ({', '.join(dropped[:3])}{', ...' if len(dropped) > 3 else ''}); pass --merge to "
                         "keep them, or remove the pack")
            old = None
        elif not same_preset:
            sys.exit(f"experiment-pack: {final} holds the {old.get('preset')} preset's results, not {s['preset']}'s; "
                     "pack into another directory")
        elif not same_config:
            sys.exit(f"experiment-pack: {final}/config.yaml differs from {out}/{s['config']}: the runs of one pack "
                     "share one config; pack into another directory")
    if old is not None:
        names = {r["name"] for r in s["runs"]}
        old_runs = [r for r in old["runs"] if r["name"] not in names]
        ds_names = {d["name"] for d in s["datasets"]}
        old_datasets = [d for d in old["datasets"] if d["name"] not in ds_names]

    # Written beside the pack, then swapped in: a failure on the way leaves the pack as it was.
    pack = final + ".new"
    shutil.rmtree(pack, ignore_errors=True)
    os.makedirs(pack)
    if old is not None:
        for rel in [r["run_dir"] for r in old_runs] + [d["dir"] for d in old_datasets] + ["derived.json"]:
            src, dst = os.path.join(final, rel), os.path.join(pack, rel)
            if os.path.isdir(src):
                shutil.copytree(src, dst)
            elif os.path.exists(src):
                shutil.copy(src, dst)

    def put(rel, text):
        path = os.path.join(pack, rel)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        if rel.endswith(".gz"):
            with gzip.GzipFile(path, "wb", mtime=0) as f:
                f.write(text.encode())
        else:
            open(path, "w").write(text)

    def results(rel):
        r = json.load(open(os.path.join(out, rel)))
        for e in r["episodes"]:
            e.pop("actions", None)  # the summary keeps how the episodes without a STOP ended
            e["metrics"] = {k: (round(v, 5) if isinstance(v, float) else v) for k, v in e["metrics"].items()}
            positions = e.pop("positions", None)
            if positions:
                path, last = [], None
                for p in positions:  # as nDTW appends a position: only when it changed
                    if p != last:
                        path.append([round(c * 1000) for c in p])
                    last = p
                e["path_mm"] = path[0] + [c - b for q, prev in zip(path[1:], path) for c, b in zip(q, prev)]
        put(rel + ".gz", json.dumps(r, separators=(",", ":")))
        return rel + ".gz"

    shutil.copy(os.path.join(out, s["config"]), os.path.join(pack, "config.yaml"))
    for d in s["datasets"]:
        d["data_dir"] = os.path.abspath(os.path.join(out, d["dir"]))
        os.makedirs(os.path.join(pack, d["dir"]), exist_ok=True)
        for f in [d["generation"]] + list(d["stats"].values()):
            shutil.copy(os.path.join(out, f), os.path.join(pack, f))
        for o in d["oracles"]:
            o["results"] = results(o["results"])
    for r in s["runs"]:
        rd = r["run_dir"]
        os.makedirs(os.path.join(pack, rd), exist_ok=True)
        tl = os.path.join(out, rd, "train_log.jsonl")
        if os.path.exists(tl):
            shutil.copy(tl, os.path.join(pack, rd, "train_log.jsonl"))
        keys = ("t", "phase", "stored", "ingest_trajectories_per_s", "ingest_steps_per_s")
        m = os.path.join(out, rd, "metrics", "learner.jsonl")
        if os.path.exists(m):
            lines = [json.loads(l) for l in open(m) if l.strip()]
            put(os.path.join(rd, "metrics", "learner.jsonl.gz"),
                "".join(json.dumps({k: l[k] for k in keys if k in l}, separators=(",", ":")) + "\n" for l in lines))
            r["metrics"] = os.path.join(rd, "metrics", "learner.jsonl.gz")
        for e in r["evals"]:
            e["results"] = results(e["results"])
        for e in r["selection"]["evals"]:
            e["results"] = results(e["results"])
    s["positions"] = "path_mm"  # every results file's episodes carry the path their nDTW was computed on

    # A pre-registered experiment: its registration, and every look at the test split
    # (this call's and, merged, the pack's earlier ones; each once, in order).
    if "preregistration" in s:
        shutil.copy(os.path.join(out, s["preregistration"]), os.path.join(pack, "preregistration.json"))
        s["preregistration"] = "preregistration.json"
    looks = []
    if old is not None and old.get("test_looks"):
        looks += [l for l in open(os.path.join(final, old["test_looks"])) if l.strip()]
    if s.get("test_looks"):
        looks += [l for l in open(os.path.join(out, s["test_looks"])) if l.strip() and l not in looks]
    if looks:
        open(os.path.join(pack, "test_looks.jsonl"), "w").write("".join(looks))
        s["test_looks"] = "test_looks.jsonl"

    # Which call of the experiment (an OUT, named by its first call's start) made each run.
    this_call = {k: s[k] for k in ("started", "wall_s", "commit", "commands")}
    for r in s["runs"]:
        r["made_by"] = s["started"]
    calls = [this_call]
    if old is not None:
        for r in old_runs:
            r.setdefault("made_by", old["started"])
        old_calls = old.get("calls", [{k: old[k] for k in ("started", "wall_s", "commit", "commands")}])
        # A call whose runs this one replaced (all of them) no longer counts.
        calls += [c for c in old_calls if c["started"] != s["started"] and
                  any(r["made_by"] == c["started"] for r in old_runs)]
        calls.sort(key=lambda c: c["started"])
        s["runs"] = sorted(old_runs + s["runs"], key=run_order)
        s["datasets"] = sorted(old_datasets + s["datasets"], key=lambda d: d["name"])
    commits = []
    for c in calls:
        for commit in c["commit"].split(", then "):
            if not commits or commits[-1] != commit:
                commits.append(commit)
    s["calls"] = calls
    s["commit"] = ", then ".join(commits)
    s["started"] = calls[0]["started"]
    s["wall_s"] = sum(c["wall_s"] for c in calls)
    s["commands"] = [cmd for c in calls for cmd in c["commands"]]
    s["derived"] = "derived.json"
    json.dump(s, open(os.path.join(pack, "summary.json"), "w"), indent=1)
    if os.path.exists(final):
        os.rename(final, final + ".old")
    os.rename(pack, final)
    shutil.rmtree(final + ".old", ignore_errors=True)


if __name__ == "__main__":
    try:
        main(sys.argv)
    except Exception:
        # The half-written DIR.new goes; the pack itself was not touched.
        if len(sys.argv) > 2:
            shutil.rmtree(sys.argv[2].rstrip("/") + ".new", ignore_errors=True)
        raise
