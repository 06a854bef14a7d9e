#!/usr/bin/env python3
"""Every file path that README.md and the docs (docs/**/*.md) name in backquotes exists.

A path is a backquoted token with a '/' that starts at a top-level directory of
the repository (common/, docs/, tests/, ...) or at ../shared/; runtime paths
(RUN/, OUT/, runs/, build/, /tmp, ...) and patterns (with * < > or a capitalised
placeholder such as PRESET or NNNNNN) are not files of the repository and are left out. Usage: doc_paths_test.py SRC
"""
import os
import re
import sys


def main():
    src = sys.argv[1]
    tops = {d for d in os.listdir(src) if os.path.isdir(os.path.join(src, d)) and not d.startswith(".")}
    tops -= {"build", "runs"}  # made by running, not committed
    docs = [os.path.join(src, "README.md")] + sorted(
        os.path.join(d, f) for d, _, files in os.walk(os.path.join(src, "docs")) for f in files if f.endswith(".md"))
    missing = []
    named = 0
    for doc in docs:
        for n, line in enumerate(open(doc, encoding="utf-8"), 1):
            for token in re.findall(r"`([^`\s]+)`", line):
                path = token.rstrip(".,:;)")
                if "/" not in path or any(c in path for c in "*<>{}$"):
                    continue
                parts = path.split("/")
                if any("NNNN" in p or (p.isupper() and len(p) > 1) for p in parts):
                    continue  # a placeholder: docs/results/PRESET, RUN/checkpoints/ckpt-NNNNNN.law
                first = path.split("/")[0]
                if first == "..":
                    if not path.startswith("../shared/"):
                        continue
                    where = os.path.normpath(os.path.join(src, path))
                elif first in tops:
                    where = os.path.join(src, path)
                else:
                    continue
                named += 1
                if not os.path.exists(where):
                    missing.append(f"{os.path.relpath(doc, src)}:{n}: `{token}` does not exist")
    if named == 0:
        print("FAILED: no path named in the docs (the scan found nothing)")
        return 1
    for m in missing:
        print("FAILED:", m)
    print(f"{named} paths named in README.md and {len(docs) - 1} docs, {len(missing)} missing")
    return 1 if missing else 0


if __name__ == "__main__":
    sys.exit(main())
