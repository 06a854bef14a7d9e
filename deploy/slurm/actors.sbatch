#!/usr/bin/env bash
#SBATCH --job-name=law-actor
#SBATCH --nodes=1
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=4
#SBATCH --time=24:00:00
# One actor per array task: actor id = LAW_ACTOR_ID_BASE (default 0) +
# SLURM_ARRAY_TASK_ID. It waits (at most LAW_WAIT_LEARNER seconds, default 600)
# for RUN/learner.addr written by the learner's job (LAW_LEARNER_JOB, if set,
# must match its job id), then runs law-actor with unicast discovery to the
# learner's address (or multicast, LAW_DDS_MULTICAST=true). By hand:
#   sbatch --array=0-7 --dependency=after:LEARNER_JOB --output=RUN_DIR/logs/actor-%a.log \
#     --export=ALL,LAW_LEARNER_JOB=LEARNER_JOB deploy/slurm/actors.sbatch RUN_DIR [law-actor args...]
set -euo pipefail
cd "${SLURM_SUBMIT_DIR:-.}"
source deploy/slurm/common.sh
RUN_DIR="${1:?usage: actors.sbatch RUN_DIR [law-actor args...]}"
shift
RUN_NAME=$(basename "$RUN_DIR" | tr -c 'A-Za-z0-9_\n' '_')
ID=$((${LAW_ACTOR_ID_BASE:-0} + ${SLURM_ARRAY_TASK_ID:?actors.sbatch runs as a job array task (sbatch --array=...)}))
law_dds_env "actor-$ID"
learner=""
for _ in $(seq 1 "${LAW_WAIT_LEARNER:-600}"); do
  if read -r job addr < "$RUN_DIR/learner.addr" 2> /dev/null && [ -n "${addr:-}" ] &&
    { [ -z "${LAW_LEARNER_JOB:-}" ] || [ "$job" = "$LAW_LEARNER_JOB" ]; }; then
    learner=$addr
    break
  fi
  sleep 1
done
[ -n "$learner" ] || { echo "actors.sbatch: no $RUN_DIR/learner.addr of job ${LAW_LEARNER_JOB:-any} after ${LAW_WAIT_LEARNER:-600} s" >&2; exit 1; }
export LAW_DDS_PEERS=$learner
[ "$LAW_DDS_MULTICAST" = true ] && LAW_DDS_PEERS=""
echo "actors.sbatch: actor $ID (task ${SLURM_ARRAY_TASK_ID} of job ${SLURM_ARRAY_JOB_ID:-?}) on $(hostname) at $LAW_DDS_ADDRESS, learner at $learner"
run_job "${LAW_BIN:-build/bin}/law-actor" --run-dir "$RUN_DIR" --run "$RUN_NAME" --actor-id "$ID" "$@"
