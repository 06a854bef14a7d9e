#!/usr/bin/env bash
# The service on several hosts: the learner on the first host of HOSTS_FILE,
# actors on the others, started over ssh, DDS over the LAN by
# deploy/cyclonedds/lan.xml (unicast discovery to the learner's address, or
# multicast with --multicast). Each process's output is streamed back into
# RUN/logs/ here; when the learner is done, the small files of the run
# (metrics, train and eval logs, store stats) are gathered into RUN/ here too.
# An actor that dies (not one the learner stopped) is restarted; Ctrl-C stops
# every process (continue with --resume).
#
#   deploy/launch.sh HOSTS_FILE [--run-dir DIR] [--config FILE] [--actors-per-host K]
#                    [--multicast] [--domain D] [--resume] [--eval-actor] [--secure]
#                    [--remote-dir DIR] [--bin DIR] [--set key=value ...] [--dry-run]
#
# HOSTS_FILE: one host a line, `HOST [ADDRESS]` ('#' starts a comment). HOST is
# what LAW_RSH reaches; ADDRESS is its IPv4 address on the LAN, which picks the
# interface DDS uses there (default: HOST resolved on this machine). Every host
# needs this checkout, built, at --remote-dir (default: this checkout's path;
# binaries in --bin, default build/bin), and the config's dataset at the same
# path (a shared file system, or copies).
# Relative --run-dir and --config paths are relative to the checkout on every
# host; on a shared file system all processes write one run directory.
# LAW_RSH (default `ssh -o BatchMode=yes`) is called as `$LAW_RSH HOST COMMAND`,
# ssh's convention: COMMAND is one string for the host's shell
# (tests/netns/nsrsh.sh does the same for network namespaces).
# --dry-run prints the command for each host and starts nothing.
# --secure: DDS Security on every host. The run's identities are made here, in
# a directory of this machine's user that is never the run directory (which a
# shared file system shows every host): LAW_SECRETS_DIR (default
# ~/.law/secrets)/RUN_NAME-<hash of RUN_DIR>/security, mode 0700, kept for a
# resume (deploy/security/make-identities.sh over lan.xml). The CA keys never
# leave it. Each host is sent only what its processes need (the CA
# certificates, the signed governance, the XML, and its own identities'
# certificate, key and signed permissions) into a node-local directory of the
# user running there, /tmp/law-secrets-<uid>/RUN_NAME-<host>, mode 0700,
# removed when the run ends; each process runs under its own identity
# (learner, actor-<id>, monitor for law top). On one file system (hosts that
# are namespaces of one machine) the hosts' directories sit side by side and
# only their owners' uids keep them apart: run the actors as another user to
# keep them from the learner's key (tests/netns/netns_secure_test.sh does).
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$PWD

usage() { sed -n '2,40p' "$0"; }
HOSTS_FILE=""
RUN_DIR=runs/lan/service
CONFIG=configs/cpu_default.yaml
PER_HOST=1
MULTICAST=false
DOMAIN=0
RESUME=()
EVAL_ACTOR=0
SECURE=0
REMOTE_DIR=$REPO
BIN=build/bin
SETS=()
DRY_RUN=0
while [ $# -gt 0 ]; do
  case "$1" in
    --run-dir) RUN_DIR="$2"; shift 2 ;;
    --config) CONFIG="$2"; shift 2 ;;
    --actors-per-host) PER_HOST="$2"; shift 2 ;;
    --multicast) MULTICAST=true; shift ;;
    --domain) DOMAIN="$2"; shift 2 ;;
    --resume) RESUME=(--resume); shift ;;
    --eval-actor) EVAL_ACTOR=1; shift ;;
    --secure) SECURE=1; shift ;;
    --remote-dir) REMOTE_DIR="$2"; shift 2 ;;
    --bin) BIN="$2"; shift 2 ;;
    --set) SETS+=(--set "$2"); shift 2 ;;
    --dry-run) DRY_RUN=1; shift ;;
    -h|--help) usage; exit 0 ;;
    -*) echo "launch: unknown argument '$1' (see --help)" >&2; exit 2 ;;
    *) [ -z "$HOSTS_FILE" ] || { echo "launch: one HOSTS_FILE only, got '$HOSTS_FILE' and '$1'" >&2; exit 2; }
       HOSTS_FILE="$1"; shift ;;
  esac
done
[ -n "$HOSTS_FILE" ] || { usage >&2; exit 2; }
[ -r "$HOSTS_FILE" ] || { echo "launch: cannot read the hosts file '$HOSTS_FILE'" >&2; exit 2; }
[[ "$PER_HOST" =~ ^[1-9][0-9]*$ ]] || { echo "launch: --actors-per-host needs a positive number, got '$PER_HOST'" >&2; exit 2; }
[[ "$DOMAIN" =~ ^[0-9]+$ ]] || { echo "launch: --domain needs a number, got '$DOMAIN'" >&2; exit 2; }
read -r -a RSH <<< "${LAW_RSH:-ssh -o BatchMode=yes}"

HOSTS=()
ADDRS=()
n=0
while read -r line || [ -n "$line" ]; do
  n=$((n + 1))
  line="${line%%#*}"
  read -r host addr extra <<< "$line" || true
  [ -n "${host:-}" ] || continue
  [ -z "${extra:-}" ] || { echo "launch: $HOSTS_FILE:$n: expected 'HOST [ADDRESS]', got '$line'" >&2; exit 2; }
  if [ -z "${addr:-}" ]; then
    addr=$(getent ahostsv4 "$host" 2> /dev/null | awk 'NR == 1 {print $1}') || true
    [ -n "$addr" ] || { echo "launch: $HOSTS_FILE:$n: cannot resolve '$host'; give its address: '$host ADDRESS'" >&2; exit 2; }
  fi
  [[ "$addr" =~ ^[0-9]+\.[0-9]+\.[0-9]+\.[0-9]+$ ]] || { echo "launch: $HOSTS_FILE:$n: '$addr' is not an IPv4 address" >&2; exit 2; }
  HOSTS+=("$host")
  ADDRS+=("$addr")
done < "$HOSTS_FILE"
[ ${#HOSTS[@]} -ge 2 ] || { echo "launch: $HOSTS_FILE needs at least 2 hosts (the learner's, then the actors'), has ${#HOSTS[@]}" >&2; exit 2; }

RUN_NAME=$(basename "$RUN_DIR" | tr -c 'A-Za-z0-9_\n' '_')
LEARNER_ADDR=${ADDRS[0]}
# Unicast discovery: the actors send it to the learner's host (and so reach
# every participant there, law top's too), the learner to every actor host.
# Multicast: no peers.
ACTOR_ADDRS=$(printf '%s\n' "${ADDRS[@]:1}" | awk '!seen[$0]++' | paste -sd, -)
LEARNER_PEERS=$ACTOR_ADDRS
ACTOR_PEERS=$LEARNER_ADDR
[ "$MULTICAST" = true ] && LEARNER_PEERS="" && ACTOR_PEERS=""
DDS_URI="${LAW_DDS_CONFIG:-file://$REMOTE_DIR/deploy/cyclonedds/lan.xml}"
RRUN=$RUN_DIR  # the run directory's path on the hosts
[[ "$RUN_DIR" = /* ]] || RRUN=$REMOTE_DIR/$RUN_DIR
# --secure: where the identities are made (this machine, never RUN_DIR), and
# where a host keeps its part (node-local; `$(id -u)` is expanded by the
# host's shell: the directory is that of the user the host runs the run as).
SECRETS="${LAW_SECRETS_DIR:-$HOME/.law/secrets}/$RUN_NAME-$(realpath -m "$RUN_DIR" | cksum | cut -d' ' -f1)"
host_secrets() { printf '/tmp/law-secrets-$(id -u)/%s-%s' "$RUN_NAME" "$(printf %s "$1" | tr -c 'A-Za-z0-9_.\n-' '_')"; }
COMMON=(--config "$CONFIG" --run-dir "$RUN_DIR" --run "$RUN_NAME" --domain "$DOMAIN" "${SETS[@]}")

# The DDS environment of a process on HOST: the XML, and with --secure its
# identity and the host's directory (a string for that host's shell).
dds_env() {
  local host="$1" identity="$2" sec
  if [ $SECURE -eq 1 ]; then
    sec=$(host_secrets "$host")
    printf 'CYCLONEDDS_URI=file://%s/cyclonedds.xml LAW_DDS_SECURITY_DIR=%s LAW_DDS_IDENTITY=%s' "$sec" "$sec" "$identity"
  else
    printf 'CYCLONEDDS_URI=%q' "$DDS_URI"
  fi
}

# The command line for process NAME on HOST with address ADDR and DDS peers
# PEERS: a string for that host's shell, which records the process's pid in
# RUN/pids/NAME.pid. Its DDS identity (secure XML only) is its name; eval-N is actor-N.
remote_cmd() {
  local host="$1" name="$2" addr="$3" peers="$4" q
  shift 4
  q=$(printf ' %q' "$@")
  printf 'cd %q && mkdir -p %q/pids && echo $$ > %q/pids/%s.pid && exec env %s LAW_DDS_ADDRESS=%q LAW_DDS_PEERS=%s LAW_DDS_MULTICAST=%s%s' \
    "$REMOTE_DIR" "$RRUN" "$RRUN" "$name" "$(dds_env "$host" "${name/#eval-/actor-}")" "$addr" "$peers" "$MULTICAST" "$q"
}

NAMES=()  # the processes, in start order
declare -A HOST_OF=() CMD_OF=()
add_proc() { NAMES+=("$1"); HOST_OF[$1]="$2"; CMD_OF[$1]="$3"; }
add_proc learner "${HOSTS[0]}" "$(remote_cmd "${HOSTS[0]}" learner "$LEARNER_ADDR" "$LEARNER_PEERS" "$BIN/law-learner" "${COMMON[@]}" "${RESUME[@]}")"
ACTOR_IDS=()
for ((h = 1; h < ${#HOSTS[@]}; h++)); do
  for ((k = 0; k < PER_HOST; k++)); do
    id=$(((h - 1) * PER_HOST + k))
    ACTOR_IDS+=("$id")
    add_proc "actor-$id" "${HOSTS[$h]}" "$(remote_cmd "${HOSTS[$h]}" "actor-$id" "${ADDRS[$h]}" "$ACTOR_PEERS" "$BIN/law-actor" "${COMMON[@]}" --actor-id "$id")"
  done
done
if [ $EVAL_ACTOR -eq 1 ]; then
  add_proc eval-100 "${HOSTS[0]}" "$(remote_cmd "${HOSTS[0]}" eval-100 "$LEARNER_ADDR" "$ACTOR_PEERS" "$BIN/law-actor" "${COMMON[@]}" --actor-id 100 --eval val_seen --eval-episodes 20)"
fi

discovery="unicast discovery (actors to $LEARNER_ADDR, the learner to $ACTOR_ADDRS)"
[ "$MULTICAST" = true ] && discovery="multicast discovery"
echo "launch: run '$RUN_NAME' in $RUN_DIR: learner on ${HOSTS[0]} ($LEARNER_ADDR), ${#ACTOR_IDS[@]} actors on $((${#HOSTS[@]} - 1)) hosts, DDS domain $DOMAIN, $discovery$([ $SECURE -eq 1 ] && echo ", DDS Security")"
# The identities each host's processes run under (--secure).
declare -A IDS_OF=()
for name in "${NAMES[@]}"; do IDS_OF[${HOST_OF[$name]}]+=" ${name/#eval-/actor-}"; done
IDS_OF[${HOSTS[0]}]+=" monitor"  # law top on the learner's host
if [ $DRY_RUN -eq 1 ]; then
  for name in "${NAMES[@]}"; do
    printf "%s@%s: %s %s '%s'\n" "$name" "${HOST_OF[$name]}" "${RSH[*]}" "${HOST_OF[$name]}" "${CMD_OF[$name]//\'/\'\\\'\'}"
  done
  exit 0
fi

if [ ${#RESUME[@]} -eq 0 ] && [ -e "$RUN_DIR/run.json" ]; then
  echo "launch: $RUN_DIR already holds a run: continue it with --resume, or remove it" >&2
  exit 1
fi
LOGS="$RUN_DIR/logs"
mkdir -p "$LOGS" "$RUN_DIR/metrics"
if [ $SECURE -eq 1 ]; then
  # Identities for every process of the run (kept if they exist: a resume keeps its keys).
  extra=""
  [ $EVAL_ACTOR -eq 1 ] && extra=100
  (umask 077 && mkdir -p "$SECRETS")
  deploy/security/make-identities.sh "$SECRETS" --run "$RUN_NAME" --actors "${#ACTOR_IDS[@]}" --actor-ids "$extra" \
    --domain "$DOMAIN" --base deploy/cyclonedds/lan.xml > "$LOGS/make-identities.log" 2>&1 ||
    { cat "$LOGS/make-identities.log" >&2; exit 1; }
  # Each host gets its part: public CA certificates, the signed governance, the
  # XML, and its own identities (never the CA keys, never another host's key).
  for host in "${!IDS_OF[@]}"; do
    files=(ca/identity_ca.pem ca/permissions_ca.pem governance.p7s cyclonedds.xml)
    for id in ${IDS_OF[$host]}; do files+=("$id/cert.pem" "$id/key.pem" "$id/permissions.p7s"); done
    sec=$(host_secrets "$host")
    tar -C "$SECRETS/security" -cf - "${files[@]}" |
      "${RSH[@]}" "$host" "umask 077 && rm -rf $sec && mkdir -p $sec && tar -xf - -C $sec" ||
      { echo "launch: could not send $host its identities" >&2; exit 1; }
  done
  # What each host was sent goes when the run ends (a resume sends it again).
  remove_host_secrets() {
    for host in "${!IDS_OF[@]}"; do "${RSH[@]}" "$host" "rm -rf $(host_secrets "$host")" < /dev/null > /dev/null 2>&1 || true; done
  }
  trap remove_host_secrets EXIT
  echo "launch: DDS Security: identities in $SECRETS/security (this machine only); each host has its own in $(host_secrets HOST) ($(for h in "${!IDS_OF[@]}"; do printf '%s:%s; ' "$h" "${IDS_OF[$h]# }"; done | sed 's/; $//'))"
fi
declare -A PID=()
start() {
  local name="$1"
  if [ "$name" = learner ]; then
    "${RSH[@]}" "${HOST_OF[$name]}" "${CMD_OF[$name]}" < /dev/null > >(tee -a "$LOGS/$name.log") 2>&1 &
  else
    "${RSH[@]}" "${HOST_OF[$name]}" "${CMD_OF[$name]}" < /dev/null >> "$LOGS/$name.log" 2>&1 &
  fi
  PID[$name]=$!
}
# Signals the remote process (by the pid it recorded, if it is still a law- binary).
signal_remote() {
  local name="$1" sig="$2" f
  f=$(printf '%q/pids/%s.pid' "$RRUN" "$name")
  "${RSH[@]}" "${HOST_OF[$name]}" "p=\$(cat $f 2>/dev/null) && grep -q law- /proc/\$p/cmdline 2>/dev/null && kill -$sig \$p" \
    < /dev/null > /dev/null 2>&1 || true
}
# wait_for_exit SECONDS NAME...: until those processes' remote shells have
# exited (the remote process with them), at most SECONDS.
wait_for_exit() {
  local secs="$1" name alive
  shift
  for _ in $(seq 1 "$secs"); do
    alive=0
    for name in "$@"; do kill -0 "${PID[$name]}" 2> /dev/null && alive=1; done
    [ $alive -eq 0 ] && break
    sleep 1
  done
  for name in "$@"; do
    kill -0 "${PID[$name]}" 2> /dev/null && echo "launch: $name on ${HOST_OF[$name]} still runs after $secs s"
  done
  return 0
}
actors_running() { local n; for n in "${!PID[@]}"; do [ "$n" != learner ] && echo "$n"; done; return 0; }
# The actors first: they finish their episodes and flush them to the learner
# (at most 60 s), then the learner stops.
stop_all() {
  trap - INT TERM
  echo "launch: stopping (the run can be continued with --resume)"
  local actors name
  mapfile -t actors < <(actors_running)
  for name in "${actors[@]}"; do signal_remote "$name" TERM; done
  wait_for_exit 90 "${actors[@]}"
  if [ -n "${PID[learner]:-}" ]; then
    signal_remote learner TERM
    wait_for_exit 60 learner
  fi
  exit 130
}
trap stop_all INT TERM

TOP="$BIN/law top --run $RUN_NAME --domain $DOMAIN"
[ $SECURE -eq 1 ] && TOP="$(dds_env "${HOSTS[0]}" monitor) $TOP"
echo "launch: logs in $LOGS/; watch on ${HOSTS[0]}: $TOP"
for name in "${NAMES[@]}"; do start "$name"; done

# Supervise: an actor that dies (not one the learner stopped) is restarted
# (an ssh failure, 255, too: after 5 s).
while kill -0 "${PID[learner]}" 2> /dev/null; do
  for name in "${NAMES[@]}"; do
    [ "$name" = learner ] && continue
    p="${PID[$name]:-}"
    [ -n "$p" ] || continue
    if ! kill -0 "$p" 2> /dev/null; then
      rc=0; wait "$p" || rc=$?
      if [ $rc -ne 0 ] && [ "$name" != eval-100 ]; then
        echo "launch: $name on ${HOST_OF[$name]} exited with code $rc: restarting it (see $LOGS/$name.log)"
        sleep 5
        start "$name"
      else
        unset "PID[$name]"
      fi
    fi
  done
  sleep 1
done
rc=0; wait "${PID[learner]}" || rc=$?
unset "PID[learner]"
# The actors flush and exit on the learner's stop; a bounded wait, then TERM
# (an actor cut off from the learner when it stopped waits for it otherwise).
mapfile -t actors < <(actors_running)
wait_for_exit 120 "${actors[@]}"
for name in "${actors[@]}"; do kill -0 "${PID[$name]}" 2> /dev/null && signal_remote "$name" TERM; done
wait_for_exit 90 "${actors[@]}"
trap - INT TERM

# Gather the run's small files from each host into RUN/ here (through a
# temporary directory: on a shared file system they are the same files).
gather() {
  local host="$1" tmp
  shift
  tmp=$(mktemp -d)
  "${RSH[@]}" "$host" "cd $(printf %q "$RRUN") 2>/dev/null && tar -cf - $* 2>/dev/null" < /dev/null |
    tar -xf - -C "$tmp" 2> /dev/null || true
  cp -rf "$tmp/." "$RUN_DIR/" 2> /dev/null || true
  rm -rf "$tmp"
}
gather "${HOSTS[0]}" run.json config.yaml train_log.jsonl eval.jsonl training.png metrics/learner.jsonl metrics/eval-100.jsonl
for ((h = 1; h < ${#HOSTS[@]}; h++)); do
  files=()
  for ((k = 0; k < PER_HOST; k++)); do files+=("metrics/actor-$(((h - 1) * PER_HOST + k)).jsonl"); done
  gather "${HOSTS[$h]}" "${files[@]}"
done
"${RSH[@]}" "${HOSTS[0]}" "cd $(printf %q "$REMOTE_DIR") && $(printf %q "$BIN")/law store stats --run-dir $(printf %q "$RUN_DIR") --json" \
  < /dev/null > "$RUN_DIR/store-stats.json.tmp" 2> /dev/null && mv "$RUN_DIR/store-stats.json.tmp" "$RUN_DIR/store-stats.json" ||
  rm -f "$RUN_DIR/store-stats.json.tmp"
if [ $rc -ne 0 ]; then
  echo "launch: the learner exited with code $rc (see $LOGS/learner.log); continue with --resume" >&2
  exit $rc
fi
echo "launch: done; logs in $LOGS/, metrics in $RUN_DIR/metrics/, store stats in $RUN_DIR/store-stats.json (the store and checkpoints stay on ${HOSTS[0]}); plots: scripts/plot-run $RUN_DIR"
