# Sourced by learner.sbatch and actors.sbatch: this node's address on the
# network DDS uses, and the environment for deploy/cyclonedds/lan.xml.
#   LAW_BIN            where the binaries are (default build/bin of the checkout)
#   LAW_DDS_INTERFACE  the interface to use (e.g. eth0, ib0); its first IPv4
#                      address is this node's (default: the first IPv4
#                      address `hostname -I` lists)
#   LAW_DDS_ADDRESS    this node's address, if known (overrides the above)
#   LAW_DDS_MULTICAST  true: multicast discovery; default false: unicast
#   LAW_DDS_SECURE     1 (submit.sh --secure): DDS Security, each job under the
#                      identity law_dds_env is given (learner, actor-<id>)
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
  [ "${LAW_DDS_SECURE:-0}" = 1 ] && export LAW_DDS_IDENTITY="$1"
  return 0
}
