#!/usr/bin/env bash
# law train and law-learner run the same DAgger driver (learner/dagger_driver.h):
# with the first write of each checkpoint failing (LAW_FAIL_AT=checkpoint.save:1),
# both retry it and go on, and both write train_log.jsonl lines with the same keys.
# Usage: driver_parity_test.sh BIN SRC
source "$(dirname "$0")/lib.sh"
make_dataset
D=80
RUN=parity_$$
make_config "$DIR/cfg.yaml" "checkpoints: {retry_seconds: 0.2}"
LAW_FAIL_AT=checkpoint.save:1 "$BIN/law" train --config "$DIR/cfg.yaml" --run-dir "$DIR/local" > "$DIR/train.log" 2>&1
check "law train completes" "[ \$? -eq 0 ] && [ -e $DIR/local/checkpoints/ckpt-000002.law ]"
LAW_FAIL_AT=checkpoint.save:1 start L "$BIN/law-learner" --config "$DIR/cfg.yaml" --run-dir "$DIR/service" --domain $D --run $RUN
start A "$BIN/law-actor" --config "$DIR/cfg.yaml" --run-dir "$DIR/service" --actor-id 0 --domain $D --run $RUN
wait_exit L 300; rc=$?
check "law-learner completes" "[ $rc -eq 0 ] && [ -e $DIR/service/checkpoints/ckpt-000002.law ]"
wait_exit A 60
for who in train L; do
  check "$who retried the failed checkpoint" \
    "grep -q 'checkpoint 1 not written: .*injected by LAW_FAIL_AT' $DIR/$who.log && grep -q 'checkpoint 1 written after 2 attempts' $DIR/$who.log"
done
keys() { python3 -c "import json, sys; print(' '.join(sorted(set().union(*[json.loads(l).keys() for l in open(sys.argv[1])]))))" "$1"; }
check "the same train_log.jsonl keys: $(keys $DIR/local/train_log.jsonl)" \
  "[ \"$(keys $DIR/local/train_log.jsonl)\" = \"$(keys $DIR/service/train_log.jsonl)\" ]"
check "the first attempt failed and the second wrote it, in both" \
  "python3 -c 'import json; [print(json.loads(l)[\"checkpoint_attempts\"]) for l in open(\"$DIR/local/train_log.jsonl\")]' | head -1 | grep -qx 2 && python3 -c 'import json; [print(json.loads(l)[\"checkpoint_attempts\"]) for l in open(\"$DIR/service/train_log.jsonl\")]' | head -1 | grep -qx 2"
finish driver_parity_test
