#!/usr/bin/env bash
# Submits a run to Slurm: the learner on one node (learner.sbatch), N actors as
# a job array (actors.sbatch) that starts once the learner's job has started.
# Run it from anywhere; the checkout must be on a file system every node
# shares (RUN_DIR too, and the config's dataset), built (scripts/setup.sh).
#
#   deploy/slurm/submit.sh RUN_DIR [--actors N] [--config FILE] [--domain D] [--multicast]
#                          [--secure] [--resume] [--set key=value ...] [--sbatch "ARGS"]
#
# --secure: DDS Security. The run's identities are made before the jobs are
# submitted (deploy/security/make-identities.sh over lan.xml), in a directory of
# the submitting user, never the run directory: LAW_SECRETS_DIR (default
# ~/.law/secrets)/RUN_NAME-<hash of RUN_DIR>/security, mode 0700. The learner
# runs as `learner`, actor task K as `actor-K`, each from a node-local copy of
# its own identity only (common.sh). Every job runs as the submitting user, who
# can read that directory: a compromised job of the same user can too. To keep
# the CA's and the learner's keys from the actor nodes, submit the actors under
# another account that is given only their identities.
#
# Logs: RUN_DIR/logs/learner-JOB.log and actor-TASK.log; watch from any node:
# build/bin/law top --run NAME --domain D (with the same LAW_DDS_* environment).
set -euo pipefail
cd "$(dirname "$0")/../.."
RUN_DIR="${1:?usage: submit.sh RUN_DIR [--actors N] [--config FILE] [--domain D] [--multicast] [--resume] [--set k=v ...] [--sbatch ARGS]}"
shift
ACTORS=4
CONFIG=configs/cpu_default.yaml
DOMAIN=0
RESUME=()
SECURE=0
SETS=()
EXTRA=""
while [ $# -gt 0 ]; do
  case "$1" in
    --actors) ACTORS="$2"; shift 2 ;;
    --config) CONFIG="$2"; shift 2 ;;
    --domain) DOMAIN="$2"; shift 2 ;;
    --multicast) export LAW_DDS_MULTICAST=true; shift ;;
    --resume) RESUME=(--resume); shift ;;
    --secure) SECURE=1; shift ;;
    --set) SETS+=(--set "$2"); shift 2 ;;
    --sbatch) EXTRA="$2"; shift 2 ;;
    *) echo "submit: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[[ "$ACTORS" =~ ^[1-9][0-9]*$ ]] || { echo "submit: --actors needs a positive number, got '$ACTORS'" >&2; exit 2; }
[[ "$RUN_DIR" = /* ]] || RUN_DIR=$PWD/$RUN_DIR
mkdir -p "$RUN_DIR/logs"
rm -f "$RUN_DIR/learner.addr"
if [ $SECURE -eq 1 ]; then
  RUN_NAME=$(basename "$RUN_DIR" | tr -c 'A-Za-z0-9_\n' '_')
  SECRETS="${LAW_SECRETS_DIR:-$HOME/.law/secrets}/$RUN_NAME-$(realpath -m "$RUN_DIR" | cksum | cut -d' ' -f1)"
  (umask 077 && mkdir -p "$SECRETS")
  deploy/security/make-identities.sh "$SECRETS" --run "$RUN_NAME" --actors "$ACTORS" --domain "$DOMAIN" \
    --base deploy/cyclonedds/lan.xml > "$RUN_DIR/logs/make-identities.log" 2>&1 ||
    { cat "$RUN_DIR/logs/make-identities.log" >&2; exit 1; }
  # The jobs' environment (sbatch --export=ALL): where the identities are, and
  # that each job copies its own and runs under it (common.sh).
  export LAW_SECRETS="$SECRETS/security" LAW_DDS_SECURE=1
fi
ARGS=(--config "$CONFIG" --domain "$DOMAIN" "${SETS[@]}")
# shellcheck disable=SC2086  # EXTRA is a list of sbatch options
LJOB=$(sbatch --parsable $EXTRA --output="$RUN_DIR/logs/learner-%j.log" deploy/slurm/learner.sbatch "$RUN_DIR" "${ARGS[@]}" "${RESUME[@]}")
LJOB=${LJOB%%;*}
# shellcheck disable=SC2086
AJOB=$(sbatch --parsable $EXTRA --array=0-$((ACTORS - 1)) --dependency=after:"$LJOB" --output="$RUN_DIR/logs/actor-%a.log" \
  --export=ALL,LAW_LEARNER_JOB="$LJOB" deploy/slurm/actors.sbatch "$RUN_DIR" "${ARGS[@]}")
AJOB=${AJOB%%;*}
echo "submit: learner job $LJOB, actors job array $AJOB (tasks 0-$((ACTORS - 1))); logs in $RUN_DIR/logs/"
