#!/usr/bin/env python3
"""The module graph, checked four ways against the source tree SRC:

1. docs/ARCHITECTURE.md's module table lists exactly the CMake targets of
   common/*, actor, learner, tools and bench, each with the project libraries
   it links;
2. every `#include "X/..."` of a project header in a target's sources (its
   .cc files and their headers) names a header of the target itself, of a
   target it links, or of one those pass on (PUBLIC/INTERFACE links): a file
   cannot use a module its target does not link; the generated headers
   (GENERATED: the idlc types, the protobuf classes, the compiled-in DDS
   configuration) belong to the target that generates them and are held to
   the same rule;
3. down only: docs/ARCHITECTURE.md's layer table gives every target a layer,
   and a target links, and includes the headers of, targets of lower layers
   only (its own headers aside): an upward or sideways dependency fails even
   when the link that would make it compile is there;
4. there is something to check: no CMakeLists.txt of the layout is missing and
   at least one target, one include and one layer were read (an empty or
   broken tree fails instead of passing on nothing).

Usage: architecture_test.py SRC        (exit 0: ok; 1: each problem printed)
"""
import os
import re
import sys

FOLDERS = ["actor", "learner", "tools", "bench"]
KEYWORDS = {"PUBLIC", "PRIVATE", "INTERFACE"}
# Headers made by the build, and the target that makes (and owns) each.
GENERATED = {"law_wire.h": "law_wire", "law_records.pb.h": "law_store", "default_config.h": "law_wire"}


def strip_comments(text):
    return re.sub(r"#[^\n]*", "", text)


def calls(text, name):
    """(args...) of every `name(...)` call in CMake text (nested parens allowed)."""
    out = []
    for m in re.finditer(r"\b" + name + r"\s*\(", text):
        depth, i = 1, m.end()
        while i < len(text) and depth:
            depth += {"(": 1, ")": -1}.get(text[i], 0)
            i += 1
        out.append(text[m.end():i - 1].split())
    return out


def read_targets(src, problems):
    """{target: {"dir", "sources", "links": {kind: [..]}}} from the layout's CMakeLists.txt."""
    files = []
    common = os.path.join(src, "common")
    if os.path.isdir(common):
        files += [os.path.join(common, d, "CMakeLists.txt") for d in sorted(os.listdir(common))
                  if os.path.isdir(os.path.join(common, d))]
    else:
        problems.append(f"{common}: missing")
    files += [os.path.join(src, f, "CMakeLists.txt") for f in FOLDERS]
    targets = {}
    for f in files:
        if not os.path.isfile(f):
            problems.append(f"{f}: missing")
            continue
        text = strip_comments(open(f).read())
        d = os.path.dirname(f)
        for call, exe in (("add_library", False), ("add_executable", True)):
            for args in calls(text, call):
                if not args or not args[0].startswith("law"):
                    continue
                sources = [a for a in args[1:] if a.endswith((".cc", ".h"))]
                targets[args[0]] = {"dir": d, "sources": sources, "executable": exe,
                                    "links": {"PUBLIC": [], "PRIVATE": [], "INTERFACE": []}}
        for args in calls(text, "target_link_libraries"):
            if not args or args[0] not in targets:
                continue
            kind = "PUBLIC"  # CMake's default for the plain signature
            for a in args[1:]:
                if a in KEYWORDS:
                    kind = a
                elif a.startswith("law"):
                    targets[args[0]]["links"][kind].append(a)
    return targets


def short(t):
    return {"law_actor_lib": "actor", "law_learner_lib": "learner"}.get(t, re.sub(r"^law_", "", t))


def check_docs(src, targets, problems):
    doc = os.path.join(src, "docs", "ARCHITECTURE.md")
    if not os.path.isfile(doc):
        problems.append(f"{doc}: missing")
        return
    rows = {}
    for line in open(doc):
        m = re.match(r"^\| `(common/[a-z]+|actor|learner|tools|bench)` \|([^|]*)\|[^|]*\|[^|]*\|([^|]*)\|", line)
        if not m:
            continue
        t = re.search(r"law[a-z_-]*", m.group(2))
        if not t:
            continue
        links = re.sub(r"\([^)]*\)", "", m.group(3))
        rows[t.group(0)] = {x.strip() for x in links.split(",") if x.strip() and x.strip() not in ("—", "-")}
    for t, info in sorted(targets.items()):
        want = {short(x) for kind in info["links"].values() for x in kind}
        if t not in rows:
            problems.append(f"docs/ARCHITECTURE.md: no row for target {t} (links {', '.join(sorted(want)) or '—'})")
        elif rows[t] != want:
            problems.append(f"docs/ARCHITECTURE.md: {t} links {sorted(want)} in CMake, the table says {sorted(rows[t])}")
    for t in sorted(set(rows) - set(targets)):
        problems.append(f"docs/ARCHITECTURE.md: row for {t}, which is no CMake target")


def usable(targets, t):
    """The targets whose headers `t` may include: itself, what it links, and
    what those pass on through PUBLIC/INTERFACE links (transitively)."""
    info = targets[t]
    out, todo = {t}, [x for kind in info["links"].values() for x in kind]
    while todo:
        x = todo.pop()
        if x in out:
            continue
        out.add(x)
        if x in targets:
            todo += targets[x]["links"]["PUBLIC"] + targets[x]["links"]["INTERFACE"]
    return out


def owners(src, targets):
    """{header path relative to SRC: owning target}: a header belongs to the
    target that compiles the .cc of its name or lists it among its sources,
    else (header-only code) to the only target of its folder, or to the
    folder's only executable."""
    own, by_dir, exes = {}, {}, {}
    for t, info in targets.items():
        by_dir.setdefault(info["dir"], []).append(t)
        if info["executable"]:
            exes.setdefault(info["dir"], []).append(t)
        for s in info["sources"]:  # a .cc owns its .h; a header listed as a source is its target's
            h = os.path.join(info["dir"], s if s.endswith(".h") else s[:-3] + ".h")
            own[os.path.relpath(h, src)] = t
    for d, ts in by_dir.items():
        for f in os.listdir(d):
            rel = os.path.relpath(os.path.join(d, f), src)
            if f.endswith(".h") and rel not in own:
                if len(ts) == 1:
                    own[rel] = ts[0]
                elif len(exes.get(d, [])) == 1:
                    own[rel] = exes[d][0]
    return own


def read_layers(src, problems):
    """{target: layer} from docs/ARCHITECTURE.md's layer table (rows `| N | `law_a`, `law_b` ... |`)."""
    doc = os.path.join(src, "docs", "ARCHITECTURE.md")
    layers = {}
    if not os.path.isfile(doc):
        return layers
    inside = False
    for line in open(doc):
        if line.startswith("| layer | targets"):
            inside = True
            continue
        if inside:
            m = re.match(r"^\| (\d+) \|([^|]*)\|", line)
            if not m:
                if not line.startswith("|---"):
                    inside = False
                continue
            for t in re.findall(r"`(law[a-z_-]*)`", m.group(2)):
                if t in layers:
                    problems.append(f"docs/ARCHITECTURE.md: layer table: {t} in two layers")
                layers[t] = int(m.group(1))
    return layers


def check_layers(targets, layers, problems):
    """Every target has a layer, and links only targets of lower layers."""
    for t in sorted(targets):
        if t not in layers:
            problems.append(f"docs/ARCHITECTURE.md: layer table: no layer for target {t}")
    for t in sorted(set(layers) - set(targets)):
        problems.append(f"docs/ARCHITECTURE.md: layer table: {t} is no CMake target")
    for t, info in sorted(targets.items()):
        for kind in info["links"].values():
            for d in kind:
                if d in layers and t in layers and layers[d] >= layers[t]:
                    way = "up" if layers[d] > layers[t] else "sideways"
                    problems.append(f"{short_dir(info)}/CMakeLists.txt: {t} (layer {layers[t]}) links {d} (layer "
                                    f"{layers[d]}): {way}, not down")


def short_dir(info):
    return os.path.basename(info["dir"]) if os.path.basename(os.path.dirname(info["dir"])) != "common" else \
        "common/" + os.path.basename(info["dir"])


def check_includes(src, targets, problems, layers=None):
    layers = layers or {}
    own = owners(src, targets)
    own.update(GENERATED)
    seen = 0
    for t, info in sorted(targets.items()):
        allowed = usable(targets, t)
        files = [os.path.join(info["dir"], s) for s in info["sources"]]
        files += [f[:-3] + ".h" for f in files if f.endswith(".cc") and os.path.isfile(f[:-3] + ".h")]
        for f in files:
            if not os.path.isfile(f):
                problems.append(f"{os.path.relpath(f, src)}: listed by target {t} but missing")
                continue
            for n, line in enumerate(open(f, errors="replace"), 1):
                m = re.match(r'\s*#\s*include\s+"((?:common/[a-z]+|actor|learner|tools)/[^"]+|' +
                             "|".join(re.escape(g) for g in GENERATED) + r')"', line)
                if not m:
                    continue
                seen += 1
                header = m.group(1)
                owner = own.get(header)
                where = f"{os.path.relpath(f, src)}:{n}"
                if owner is not None and owner != t and owner in layers and t in layers and \
                        layers[owner] >= layers[t]:
                    way = "up" if layers[owner] > layers[t] else "sideways"
                    problems.append(f"{where}: target {t} (layer {layers[t]}) includes {header} of {owner} (layer "
                                    f"{layers[owner]}): {way}, not down")
                    continue
                if owner is None:
                    if not os.path.isfile(os.path.join(src, header)):
                        problems.append(f"{where}: includes {header}, which does not exist")
                    else:
                        problems.append(f"{where}: includes {header}, which no single target owns")
                elif owner not in allowed:
                    problems.append(f"{where}: target {t} includes {header} of {owner}, which it does not link "
                                    f"(it may use: {', '.join(sorted(x for x in allowed if x.startswith('law')))})")
    return seen


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    src = os.path.abspath(sys.argv[1])
    problems = []
    targets = read_targets(src, problems)
    if not targets:
        problems.append(f"{src}: no targets found (an empty or broken tree is not a passing one)")
    layers = read_layers(src, problems)
    if targets and not layers:
        problems.append(f"{src}/docs/ARCHITECTURE.md: no layer table (| layer | targets |) read")
    includes = check_includes(src, targets, problems, layers) if targets else 0
    if targets and includes == 0:
        problems.append(f"{src}: no project #include read in any target's sources")
    if targets and layers:
        check_layers(targets, layers, problems)
    check_docs(src, targets, problems)
    if problems:
        print("FAILED: the module graph does not hold:")
        for p in problems:
            print("  " + p)
        return 1
    print(f"ok: {len(targets)} targets, {includes} project includes, each of a target linked and below; the tables "
          f"in docs/ARCHITECTURE.md match")
    return 0


if __name__ == "__main__":
    sys.exit(main())
