#!/usr/bin/env bash
# deploy/slurm/ without Slurm: submit.sh against a stand-in `sbatch` that
# records its arguments, then learner.sbatch and actors.sbatch run as Slurm
# would run them (SLURM_* variables set by hand), each in its own network
# namespace with its own address, joined by veth pairs to a bridge:
#  1. submit.sh submits learner.sbatch, then actors.sbatch as a job array of N
#     tasks that depends on the learner's job and is told its id;
#  2. the actors start first and wait for RUN/learner.addr (one of another
#     job is ignored); the learner writes it with its job id and its address
#     (from LAW_DDS_INTERFACE=eth0); each actor (address from hostname -I)
#     finds it there, one DAgger iteration runs end to end, every episode the
#     actors finished is stored once;
#  3. an actor whose learner never comes gives up after LAW_WAIT_LEARNER s;
#  4. submit.sh --secure makes the run's identities before submitting, outside
#     the run directory, and each job runs under its own (learner,
#     actor-<task>) from a node-local 0700 copy of that identity alone,
#     removed when the job ends.
# Not tested: Slurm itself (scheduling, --dependency, %a/%j in --output).
# Needs root and ip netns (else skipped, 77).
# Usage: netns_slurm_test.sh BIN SRC
source "$2/tests/service/lib.sh"
source "$(dirname "$0")/netns_lib.sh"
netns_require
D=78
make_dataset
make_config "$DIR/cfg.yaml" "service: {resend_seconds: 2}"
netns_up L A B || { echo "FAILED: could not set up the namespaces"; exit 1; }
RUN="$DIR/slurm"

# --- 1. submit.sh with a stand-in sbatch (prints a job id, records its arguments).
mkdir -p "$DIR/fakebin"
cat > "$DIR/fakebin/sbatch" << EOF
#!/bin/sh
n=\$(( \$(cat "$DIR/sbatch.n" 2>/dev/null || echo 4241) + 1 ))
echo \$n > "$DIR/sbatch.n"
echo "\$*" >> "$DIR/sbatch.log"
echo "\$n;cluster"
EOF
chmod +x "$DIR/fakebin/sbatch"
PATH="$DIR/fakebin:$PATH" "$SRC/deploy/slurm/submit.sh" "$RUN" --actors 2 --config "$DIR/cfg.yaml" --domain $D \
  --set dagger.iterations=1 > "$DIR/submit.log" 2>&1
rc=$?
check "submit.sh: exit 0, two submissions" "[ $rc -eq 0 ] && [ \$(wc -l < $DIR/sbatch.log) -eq 2 ] && grep -q 'learner job 4242, actors job array 4243' $DIR/submit.log"
check "submit.sh: the learner's job, its log in RUN/logs" \
  "head -n 1 $DIR/sbatch.log | grep -q -- '--output=$RUN/logs/learner-%j.log deploy/slurm/learner.sbatch $RUN --config $DIR/cfg.yaml --domain $D --set dagger.iterations=1'"
check "submit.sh: the actors' job array of 2 tasks after the learner's job, told its id" \
  "tail -n 1 $DIR/sbatch.log | grep -q -- '--array=0-1 --dependency=after:4242 --output=$RUN/logs/actor-%a.log --export=ALL,LAW_LEARNER_JOB=4242 deploy/slurm/actors.sbatch $RUN'"

# --- 2. the jobs as Slurm would run them: from the checkout, in the namespaces.
echo "999 10.9.9.9" > "$RUN/learner.addr" # another job's, stale
job() {
  local name="$1" host="$2"
  shift 2
  start "$name" ip netns exec "$(ns_name "$host")" env SLURM_SUBMIT_DIR="$SRC" LAW_BIN="$BIN" "$@"
}
for t in 0 1; do
  h=A
  [ $t -eq 1 ] && h=B
  job actor$t $h SLURM_ARRAY_TASK_ID=$t SLURM_ARRAY_JOB_ID=4243 LAW_LEARNER_JOB=4242 \
    bash "$SRC/deploy/slurm/actors.sbatch" "$RUN" --config "$DIR/cfg.yaml" --domain $D
done
sleep 2
check "the actors wait for the learner's address (another job's is ignored)" \
  "kill -0 ${PIDS[actor0]} && ! grep -q 'learner at' $DIR/actor0.log"
job learner L SLURM_JOB_ID=4242 LAW_DDS_INTERFACE=eth0 \
  bash "$SRC/deploy/slurm/learner.sbatch" "$RUN" --config "$DIR/cfg.yaml" --domain $D --set dagger.iterations=1
check "the learner writes RUN/learner.addr: its job id and address" "wait_for $RUN/learner.addr '^4242 $(ns_addr L)\$' 30"
wait_exit learner 180
rc=$?
check "the learner completes iteration 0 and exits 0" "[ $rc -eq 0 ] && [ -e $RUN/checkpoints/ckpt-000001.law ]"
for t in 0 1; do
  wait_exit actor$t 60
  rc=$?
  h=A
  [ $t -eq 1 ] && h=B
  check "actor $t: at its own address, found the learner at its, flushed, exit 0" \
    "[ $rc -eq 0 ] && grep -q 'actor $t (task $t of job 4243) on .* at $(ns_addr $h), learner at $(ns_addr L)' $DIR/actor$t.log && grep -q 'every trajectory is durable' $DIR/actor$t.log"
done
stats=$(stat_json "$RUN")
n=$(echo "$stats" | json_get "['trajectories']")
sent=$(flushed_episodes "$DIR/actor0.log" "$DIR/actor1.log")
check "every episode the actors finished ($sent) is stored once ($n)" \
  "[ $sent -gt 0 ] && [ $sent -eq $n ] && [ \"\$(echo '$stats' | json_get \"['duplicates']\")\" = 0 ]"

# --- 3. no learner: the actor gives up.
job lonely A SLURM_ARRAY_TASK_ID=5 LAW_LEARNER_JOB=77 LAW_WAIT_LEARNER=2 \
  bash "$SRC/deploy/slurm/actors.sbatch" "$RUN" --config "$DIR/cfg.yaml" --domain $D
wait_exit lonely 30
rc=$?
check "an actor whose learner never comes gives up, saying so" "[ $rc -eq 1 ] && grep -q 'no .*learner.addr of job 77 after 2 s' $DIR/lonely.log"
# --- 4. --secure: identities first, then each job under its own.
SRUN="$DIR/slurm-sec"
printf '#!/bin/sh\necho "$LAW_DDS_SECURE $LAW_SECRETS" >> "%s/sbatch-sec.env"\necho "4300;cluster"\n' "$DIR" > "$DIR/fakebin/sbatch"
PATH="$DIR/fakebin:$PATH" LAW_SECRETS_DIR="$DIR/secrets" "$SRC/deploy/slurm/submit.sh" "$SRUN" --actors 2 \
  --config "$DIR/cfg.yaml" --domain $D --secure > "$DIR/submit-sec.log" 2>&1
rc=$?
MADE=$(ls -d "$DIR"/secrets/slurm_sec-*/security 2> /dev/null)
check "submit.sh --secure: the identities exist before the jobs are submitted, outside the run directory" \
  "[ $rc -eq 0 ] && [ -s $MADE/learner/key.pem ] && [ -s $MADE/actor-1/key.pem ] && [ -s $MADE/cyclonedds.xml ] && [ -z \"\$(find $SRUN -name '*key*.pem')\" ] && [ \$(stat -c %a $DIR/secrets/slurm_sec-*) = 700 ]"
check "submit.sh --secure: both jobs are told where the identities are" \
  "[ \$(grep -c '^1 $MADE\$' $DIR/sbatch-sec.env) -eq 2 ]"
# The jobs' environment as common.sh makes it (the binaries stand-ins that print
# it, and what their security directory holds).
mkdir -p "$DIR/fakelaw"
printf '#!/bin/sh\necho "identity=$LAW_DDS_IDENTITY uri=$CYCLONEDDS_URI mode=$(stat -c %%a "$LAW_DDS_SECURITY_DIR")"\n(cd "$LAW_DDS_SECURITY_DIR" && find . -name "*.pem" | sort | tr "\\n" " ")\n' \
  > "$DIR/fakelaw/law-actor"
cp "$DIR/fakelaw/law-actor" "$DIR/fakelaw/law-learner"
chmod +x "$DIR/fakelaw/law-actor" "$DIR/fakelaw/law-learner"
echo "4300 127.0.0.1" > "$SRUN/learner.addr"
for who in learner actors; do
  (cd "$SRC" && env SLURM_SUBMIT_DIR="$SRC" LAW_BIN="$DIR/fakelaw" LAW_DDS_ADDRESS=127.0.0.1 LAW_DDS_SECURE=1 \
    LAW_SECRETS="$MADE" TMPDIR="$DIR/node-tmp" SLURM_ARRAY_TASK_ID=1 SLURM_JOB_ID=4300 \
    bash "deploy/slurm/$who.sbatch" "$SRUN") > "$DIR/job-$who.log" 2>&1
done
NODE="$DIR/node-tmp/law-secrets-$(id -u)"
check "the secure jobs run as learner and actor-1, from node-local 0700 copies" \
  "grep -q 'identity=learner uri=file://$NODE/4300-learner/cyclonedds.xml mode=700' $DIR/job-learner.log && grep -q 'identity=actor-1 uri=file://$NODE/4300-actor-1/cyclonedds.xml mode=700' $DIR/job-actors.log"
check "an actor job's copy holds its own identity and the CA certificates, nothing else" \
  "grep -qx './actor-1/cert.pem ./actor-1/key.pem ./ca/identity_ca.pem ./ca/permissions_ca.pem ' $DIR/job-actors.log"
check "the jobs' copies are removed when they end" "[ ! -e $NODE/4300-learner ] && [ ! -e $NODE/4300-actor-1 ]"
finish netns_slurm_test
