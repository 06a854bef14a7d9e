#!/usr/bin/env bash
# docs/ARCHITECTURE.md's module table matches the CMake files exactly: every
# target is in the table, every row is a target, and each row's "links
# (project)" column is the set of project libraries the target links.
# Usage: architecture_test.sh SOURCE_DIR
set -u
SRC="$1"
fail=0
short() { sed -E 's/^law_(actor|learner)_lib$/\1/; s/^law_//'; }

# "target dep dep ..." per target, from add_library/add_executable and target_link_libraries.
cmake_deps() {
  for f in "$SRC"/common/*/CMakeLists.txt "$SRC"/actor/CMakeLists.txt "$SRC"/learner/CMakeLists.txt \
           "$SRC"/tools/CMakeLists.txt "$SRC"/bench/CMakeLists.txt; do
    awk '/(add_library|add_executable)\(law/ { t = $0; sub(/.*(add_library|add_executable)\(/, "", t); sub(/[ )].*/, "", t); print "T " t }
         /target_link_libraries\(/ { buf = ""; on = 1 }
         on { buf = buf " " $0 }
         on && /\)/ { print "L " buf; on = 0 }' "$f"
  done | while read -r kind rest; do
    if [ "$kind" = T ]; then echo "$rest"; continue; fi
    target=$(echo "$rest" | sed -E 's/.*target_link_libraries\( *([a-z_-]+).*/\1/')
    deps=$(echo "$rest" | grep -oE '\blaw_[a-z_]+' | grep -vx "$target" | short | sort -u | tr '\n' ' ')
    echo "$target $deps"
  done | awk '{ t = $1; $1 = ""; d[t] = d[t] $0 } END { for (t in d) print t, d[t] }'
}

doc_deps() {
  grep -E '^\| `(common/[a-z]+|actor|learner|tools|bench)` \|' "$SRC/docs/ARCHITECTURE.md" | while IFS='|' read -r _ folder target _ _ links _; do
    t=$(echo "$target" | grep -oE 'law[a-z_-]*' | head -1)
    deps=$(echo "$links" | sed -E 's/\([^)]*\)//g' | tr ',' '\n' | sed -E 's/[ —-]//g' | grep -v '^$' | sort -u | tr '\n' ' ')
    echo "$t $deps"
  done
}

normalise() { while read -r t deps; do echo "$t $(echo $deps | tr ' ' '\n' | grep -v '^$' | sort -u | tr '\n' ' ')"; done | sort; }
diff <(cmake_deps | normalise) <(doc_deps | normalise) > /tmp/architecture_diff.$$ 
if [ -s /tmp/architecture_diff.$$ ]; then
  echo "FAILED: docs/ARCHITECTURE.md and the CMake files disagree (< CMake, > docs):"
  cat /tmp/architecture_diff.$$
  fail=1
else
  echo "ok: $(cmake_deps | wc -l) targets, their project links as documented"
fi
rm -f /tmp/architecture_diff.$$
exit $fail
