# Sourced by learner.sbatch and actors.sbatch: this node's address on the
# network DDS uses, and the environment for deploy/cyclonedds/lan.xml.
#   LAW_BIN            where the binaries are (default build/bin of the checkout)
#   LAW_DDS_INTERFACE  the interface to use (e.g. eth0, ib0); its first IPv4
#                      address is this node's (default: the first IPv4
#                      address `hostname -I` lists)
#   LAW_DDS_ADDRESS    this node's address, if known (overrides the above)
#   LAW_DDS_MULTICAST  true: multicast discovery; default false: unicast
#   LAW_DDS_SECURE     1 (submit.sh --secure): DDS Security, each job under the
#                      identity law_dds_env is given (learner, actor-<id>),
#                      copied from LAW_SECRETS (the submitter's identities)
#                      into a node-local 0700 directory of its own,
#                      TMPDIR/law-secrets-<uid>/<job>-<identity>, that holds
#                      only that identity and the CA certificates (never a CA
#                      key) and is removed when the job ends (run_job)
node_address() {
  if [ -n "${LAW_DDS_ADDRESS:-}" ]; then
    echo "$LAW_DDS_ADDRESS"
  elif [ -n "${LAW_DDS_INTERFACE:-}" ]; then
    ip -4 -o addr show dev "$LAW_DDS_INTERFACE" | awk '{split($4, a, "/"); print a[1]; exit}'
  else
    hostname -I | tr ' ' '\n' | grep -m1 -E '^[0-9]+\.[0-9]+\.[0-9]+\.[0-9]+$'
  fi
}
law_dds_env() {  # law_dds_env IDENTITY
  LAW_DDS_ADDRESS=$(node_address) || true
  [ -n "$LAW_DDS_ADDRESS" ] || { echo "slurm: no IPv4 address for this node (set LAW_DDS_INTERFACE or LAW_DDS_ADDRESS)" >&2; exit 1; }
  export LAW_DDS_ADDRESS
  export LAW_DDS_MULTICAST="${LAW_DDS_MULTICAST:-false}"
  export CYCLONEDDS_URI="${LAW_DDS_CONFIG:-file://$PWD/deploy/cyclonedds/lan.xml}"
  [ "${LAW_DDS_SECURE:-0}" = 1 ] && law_identity "$1"
  return 0
}
law_identity() {  # law_identity IDENTITY: this job's copy of its identity (LAW_DDS_SECURE=1)
  local dst="${TMPDIR:-/tmp}/law-secrets-$(id -u)/${SLURM_JOB_ID:-$$}-$1"
  [ -n "${LAW_SECRETS:-}" ] || { echo "slurm: LAW_DDS_SECURE=1 needs LAW_SECRETS (submit.sh --secure sets it)" >&2; exit 1; }
  (umask 077 && rm -rf "$dst" && mkdir -p "$dst" &&
    tar -C "$LAW_SECRETS" -cf - ca/identity_ca.pem ca/permissions_ca.pem governance.p7s cyclonedds.xml \
      "$1/cert.pem" "$1/key.pem" "$1/permissions.p7s" | tar -xf - -C "$dst") ||
    { echo "slurm: cannot copy identity $1 from $LAW_SECRETS to $dst" >&2; exit 1; }
  LAW_JOB_SECRETS=$dst
  export CYCLONEDDS_URI="file://$dst/cyclonedds.xml" LAW_DDS_SECURITY_DIR="$dst" LAW_DDS_IDENTITY="$1"
}
run_job() {  # run_job BIN ARGS...: runs it; the job's identity copy goes when it ends
  [ -n "${LAW_JOB_SECRETS:-}" ] || exec "$@"
  "$@" &
  local pid=$! rc=0
  trap 'kill -TERM $pid 2> /dev/null' TERM INT
  wait $pid || rc=$?
  while kill -0 $pid 2> /dev/null; do
    rc=0
    wait $pid || rc=$?
  done
  rm -rf "$LAW_JOB_SECRETS"
  return $rc
}
