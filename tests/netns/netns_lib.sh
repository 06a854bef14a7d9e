# Sourced by the netns tests after tests/service/lib.sh. A private switch: one
# network namespace holding a Linux bridge, and one namespace per host (the
# learner's, each actor's), joined to it by a veth pair whose host end is
# eth0 with an address in 10.231.S.0/24 (S from this shell's pid). Nothing is
# created in the root namespace; every name includes $$, so two runs cannot
# collide. netns_require exits with 77 (ctest's SKIP_RETURN_CODE) without
# root or without `ip netns`; the namespaces are deleted on exit (also after
# SIGTERM/SIGINT), after lib.sh's cleanup has killed the processes this test
# started, and those a killed run left are deleted by the next run.
#
#   netns_require                   skip unless root and ip netns work
#   netns_up HOST...                create the switch and one namespace per HOST
#   ns_name HOST / ns_addr HOST     its namespace / its address
#   link_down HOST / link_up HOST   the switch side of HOST's veth pair
#   ns_bytes HOST                   bytes received + sent on HOST's eth0
#   ns_groups HOST                  the multicast groups HOST's eth0 has joined
NS_PREFIX="lawnet$$"
NS_SUBNET="10.231.$(($$ % 250 + 1))"
declare -A NS_ADDR=()
NS_LIST=()

netns_require() {
  if [ "$(id -u)" -ne 0 ]; then
    echo "SKIP: this test needs root (it creates network namespaces with ip netns)"
    exit 77
  fi
  if ! command -v ip > /dev/null || ! ip netns add "${NS_PREFIX}probe" 2> "$DIR/netns-probe.err"; then
    echo "SKIP: ip netns does not work here ($(cat "$DIR/netns-probe.err" 2> /dev/null)); install iproute2, run as root"
    exit 77
  fi
  ip netns del "${NS_PREFIX}probe"
  # Namespaces a killed run of these tests left (SIGKILL runs no trap): those
  # whose creating shell is gone.
  for ns in $(ip netns list | awk '{print $1}' | grep -E '^lawnet[0-9]+' || true); do
    local pid="${ns#lawnet}"
    pid="${pid%%[!0-9]*}"
    kill -0 "$pid" 2> /dev/null || ip netns del "$ns" 2> /dev/null
  done
}

netns_down() {
  for ns in "${NS_LIST[@]}"; do ip netns del "$ns" 2> /dev/null; done
  NS_LIST=()
}
# lib.sh's cleanup kills this test's processes first; a namespace goes away
# once its last process has.
trap 'cleanup; netns_down' EXIT
trap 'exit 143' TERM INT  # so that the EXIT trap runs

ns_name() { echo "${NS_PREFIX}$1"; }
ns_addr() { echo "${NS_ADDR[$1]}"; }

netns_up() {
  local sw="${NS_PREFIX}sw" i=1
  ip netns add "$sw" && NS_LIST+=("$sw") || return 1
  ip -n "$sw" link add br0 type bridge || return 1
  ip -n "$sw" link set br0 up
  ip -n "$sw" link set lo up
  for h in "$@"; do
    local ns="${NS_PREFIX}$h"
    ip netns add "$ns" && NS_LIST+=("$ns") || return 1
    # IPv4 only, as lan.xml (and no IPv6 neighbour discovery on the links).
    ip netns exec "$ns" sh -c 'echo 1 > /proc/sys/net/ipv6/conf/all/disable_ipv6; echo 1 > /proc/sys/net/ipv6/conf/default/disable_ipv6' 2> /dev/null
    ip link add eth0 netns "$ns" type veth peer name "p$h" netns "$sw" || return 1
    ip -n "$sw" link set "p$h" master br0 up
    NS_ADDR[$h]="$NS_SUBNET.$i"
    ip -n "$ns" addr add "${NS_ADDR[$h]}/24" dev eth0
    ip -n "$ns" link set eth0 up
    ip -n "$ns" link set lo up
    i=$((i + 1))
  done
  # Bounded wait until every host's link has carrier (both veth ends up).
  for h in "$@"; do
    local ok=1
    for _ in $(seq 1 50); do
      ip -n "${NS_PREFIX}$h" -o link show eth0 | grep -q LOWER_UP && { ok=0; break; }
      sleep 0.1
    done
    [ $ok -eq 0 ] || { echo "netns: eth0 of $h has no carrier"; return 1; }
  done
}

link_down() { ip -n "${NS_PREFIX}sw" link set "p$1" down; }
link_up() { ip -n "${NS_PREFIX}sw" link set "p$1" up; }
ns_bytes() {
  local s=/sys/class/net/eth0/statistics
  ip netns exec "${NS_PREFIX}$1" sh -c "echo \$((\$(cat $s/rx_bytes) + \$(cat $s/tx_bytes)))"
}
ns_groups() { ip -n "${NS_PREFIX}$1" maddr show dev eth0 | awk '$1 == "inet" {print $2}' | paste -sd' ' -; }
