#!/usr/bin/env bash
#SBATCH --job-name=law-learner
#SBATCH --nodes=1
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=8
#SBATCH --time=24:00:00
# The learner of a run on one node. It writes RUN/learner.addr ("JOB_ID
# ADDRESS") for the actors' job array (actors.sbatch) to find it, then runs
# law-learner. Submit both with deploy/slurm/submit.sh, or by hand from the
# checkout (on a shared file system, RUN_DIR absolute):
#   sbatch --output=RUN_DIR/logs/learner-%j.log deploy/slurm/learner.sbatch RUN_DIR [law-learner args...]
set -euo pipefail
cd "${SLURM_SUBMIT_DIR:-.}"  # Slurm runs a copy of this script: the checkout is where sbatch ran
source deploy/slurm/common.sh
RUN_DIR="${1:?usage: learner.sbatch RUN_DIR [law-learner args...]}"
shift
RUN_NAME=$(basename "$RUN_DIR" | tr -c 'A-Za-z0-9_\n' '_')
law_dds_env learner
# Unicast: the learner sends no discovery of its own (the actors are not known
# yet); it answers each actor's, which goes to this address.
export LAW_DDS_PEERS=""
mkdir -p "$RUN_DIR/logs"
echo "${SLURM_JOB_ID:-0} $LAW_DDS_ADDRESS" > "$RUN_DIR/learner.addr.tmp"
mv "$RUN_DIR/learner.addr.tmp" "$RUN_DIR/learner.addr"
echo "learner.sbatch: job ${SLURM_JOB_ID:-?} on $(hostname) at $LAW_DDS_ADDRESS, run '$RUN_NAME' in $RUN_DIR"
run_job "${LAW_BIN:-build/bin}/law-learner" --run-dir "$RUN_DIR" --run "$RUN_NAME" "$@"
