#!/usr/bin/env bash
# A test of the architecture test (architecture_test.py): it passes on this
# tree, and fails, saying why, on an empty tree, on a copy with a planted
# include of a module its target does not link, on a copy missing a
# CMakeLists.txt, on an upward and a sideways include whose link is there, and
# on a generated header used outside its generator. Usage: architecture_selftest.sh SOURCE_DIR
source "$(dirname "$0")/lib.sh" "$1"
SRC="$1"
T="$(dirname "$0")/architecture_test.py"
copy() {  # the parts of the tree the test reads
  mkdir -p "$1" && cp -r "$SRC"/common "$SRC"/actor "$SRC"/learner "$SRC"/tools "$SRC"/bench "$SRC"/docs "$1"/
}
check "this tree passes" "python3 $T $SRC > $DIR/real.log && grep -q '^ok: [1-9][0-9]* targets, [1-9][0-9]* project includes' $DIR/real.log"
mkdir -p "$DIR/empty"
check "an empty tree fails" "! python3 $T $DIR/empty > $DIR/empty.log && grep -q 'no targets found' $DIR/empty.log"
copy "$DIR/planted"
sed -i '1a #include "common/sim/simulator.h"' "$DIR/planted/learner/ledger.cc"
check "a planted include fails, by file, line and target" \
  "! python3 $T $DIR/planted > $DIR/planted.log && grep -q 'learner/ledger.cc:2: target law_learner_core includes common/sim/simulator.h of law_sim, which it does not link' $DIR/planted.log"
copy "$DIR/nocmake"
rm "$DIR/nocmake/learner/CMakeLists.txt"
check "a missing CMakeLists.txt fails" "! python3 $T $DIR/nocmake > $DIR/nocmake.log && grep -q 'learner/CMakeLists.txt: missing' $DIR/nocmake.log"
copy "$DIR/nolink"
sed -i 's/target_link_libraries(law_wire_contract PUBLIC law_wire law_store law_core)/target_link_libraries(law_wire_contract PUBLIC law_wire law_core)/' "$DIR/nolink/common/wire/CMakeLists.txt"
check "an include whose link was removed fails" \
  "! python3 $T $DIR/nolink > $DIR/nolink.log && grep -q 'target law_wire_contract includes common/store/' $DIR/nolink.log"
# An upward include with the link that makes it compile: common/store using the learner.
copy "$DIR/upward"
sed -i '1a #include "learner/ledger.h"' "$DIR/upward/common/store/trajectory_store.cc"
sed -i 's/target_link_libraries(law_store PUBLIC/target_link_libraries(law_store PUBLIC law_learner_core/' \
  "$DIR/upward/common/store/CMakeLists.txt"
check "an upward include fails even when linked" \
  "! python3 $T $DIR/upward > $DIR/upward.log && grep -q 'common/store/trajectory_store.cc:2: target law_store (layer 2) includes learner/ledger.h of law_learner_core (layer 5): up, not down' $DIR/upward.log && grep -q 'law_store (layer 2) links law_learner_core (layer 5): up, not down' $DIR/upward.log"
# A sideways one, linked too: the learner's library using the actor's.
copy "$DIR/sideways"
sed -i '1a #include "actor/outbox.h"' "$DIR/sideways/learner/trainer.cc"
sed -i 's/target_link_libraries(law_learner_lib PUBLIC/target_link_libraries(law_learner_lib PUBLIC law_actor_lib/' \
  "$DIR/sideways/learner/CMakeLists.txt"
check "a sideways include fails even when linked" \
  "! python3 $T $DIR/sideways > $DIR/sideways.log && grep -q 'learner/trainer.cc:2: target law_learner_lib (layer 6) includes actor/outbox.h of law_actor_lib (layer 6): sideways, not down' $DIR/sideways.log"
# A generated header is its generator's: the protobuf classes outside common/store.
copy "$DIR/generated"
sed -i '1a #include "law_records.pb.h"' "$DIR/generated/common/metrics/metrics.cc"
check "a generated header is its generating target's" \
  "! python3 $T $DIR/generated > $DIR/generated.log && grep -q 'common/metrics/metrics.cc:2: target law_metrics (layer 2) includes law_records.pb.h of law_store (layer 2): sideways' $DIR/generated.log"
for f in planted nocmake nolink upward sideways generated; do sed 's/^/  /' "$DIR/$f.log" | head -4; done
finish architecture_selftest
