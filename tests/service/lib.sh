# Sourced by the service tests. Arguments: BIN (build/bin) SRC (source dir).
# Gives: DIR (scratch, removed on exit), check/finish, a tiny dataset and
# config (make_dataset, make_config NAME [yaml lines]), start NAME CMD... (runs
# in the background, logs to DIR/NAME.log, remembers the pid), wait_exit NAME
# SECONDS (its exit code, or 124 after killing it), check_exactly_once (stored =
# flushed, no duplicates), refused_kinds/refused_kind (a process's refusals by
# kind, from its metrics), and a cleanup that kills only the processes this
# test started.
set -u
BIN="$1"
SRC="$2"
export CYCLONEDDS_URI="file://$SRC/deploy/cyclonedds/loopback.xml"
DIR=$(mktemp -d)
declare -A PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill -9 "$p" 2>/dev/null; done
  [ -n "${KEEP:-}" ] && echo "kept $DIR" || rm -rf "$DIR"
}
trap cleanup EXIT
fail=0
check() { if eval "$2"; then echo "ok: $1"; else echo "FAILED: $1"; fail=1; fi; }
finish() {
  if [ $fail -ne 0 ]; then
    for f in "$DIR"/*.log; do echo "----- $f"; tail -n 25 "$f"; done
    exit 1
  fi
  echo "$1: all checks passed"
}

make_dataset() {
  "$BIN/law" dataset gen --out "$DIR/ds" --houses 2 --val-unseen-houses 0 --episodes-per-house 8 \
    --val-episodes-per-house 2 --seed 4 --two-floor-every 0 > /dev/null 2>&1
}

# make_config FILE [extra top-level YAML lines...]; CFG_ITERATIONS and CFG_UPDATE_SIZE
# (default 2 and 8) set the DAgger schedule, e.g. CFG_ITERATIONS=4 make_config ...
make_config() {
  local f="$1"
  shift
  cat > "$f" <<YAML
seed: 3
dataset: {dir: $DIR/ds}
policy: {hidden: 32, text_hidden: 16, depth_size: 16, rgb_size: 16, depth_channels: 8, rgb_channels: 8, spatial_embed: 4, depth_out: 8, rgb_out: 8, glove: $SRC/../shared/data/r2r_vlnce_v1-3/embeddings.json.gz}
dagger: {iterations: ${CFG_ITERATIONS:-2}, update_size: ${CFG_UPDATE_SIZE:-8}, epochs: 2, batch_size: 3, p: 0.5}
collect: {envs: 2, max_steps: 120, threads: 1}
YAML
  for line in "$@"; do echo "$line" >> "$f"; done
}

start() {
  local name="$1"
  shift
  "$@" > "$DIR/$name.log" 2>&1 &
  PIDS[$name]=$!
}

wait_exit() {
  local name="$1" secs="$2" pid="${PIDS[$1]}"
  for _ in $(seq 1 $((secs * 10))); do
    if ! kill -0 "$pid" 2>/dev/null; then
      wait "$pid"
      local rc=$?
      unset "PIDS[$name]"
      return $rc
    fi
    sleep 0.1
  done
  kill -9 "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
  unset "PIDS[$name]"
  echo "$name did not exit within $secs s" >&2
  return 124
}

# wait_for FILE PATTERN SECONDS
wait_for() {
  for _ in $(seq 1 $(($3 * 10))); do grep -q "$2" "$1" 2>/dev/null && return 0; sleep 0.1; done
  return 1
}

# Sum of the "flushed: every trajectory is durable (N episodes" counts in the given logs.
flushed_episodes() { cat "$@" | sed -n 's/.*every trajectory is durable (\([0-9]*\) episodes.*/\1/p' | awk '{s+=$1} END {print s+0}'; }
stat_json() { "$BIN/law" store stats --run-dir "$1" --json; }
# check_exactly_once RUNDIR ACTOR_LOG...: the check that every episode the actors
# flushed (their logs' counts) is in RUNDIR's store once: stored = flushed and no
# duplicate key. Leaves stats (the store's JSON), n (stored) and sent (flushed).
check_exactly_once() {
  local run="$1"
  shift
  stats=$(stat_json "$run")
  n=$(echo "$stats" | json_get "['trajectories']")
  sent=$(flushed_episodes "$@")
  check "every episode the actors finished ($sent) is stored exactly once ($n)" \
    "[ $sent -eq $n ] && [ \"\$(echo '$stats' | json_get \"['duplicates']\")\" = 0 ]"
}
# seqs_gapless LIST ACTOR: the actor's seqs in LIST (`law store list`'s output) are 0..n-1, n > 0.
seqs_gapless() {
  awk -v a="$2" '!/^#/ && $3 == a { print $5 }' "$1" | sort -n | awk 'BEGIN { n = 0 } $1 != n { exit 1 } { n++ } END { exit n == 0 }'
}
# refused_kinds METRICS OUT: what a process counted as refused, from the last line of
# its metrics file (RUN/metrics/*.jsonl), into OUT as "KIND COUNT" lines and "total N";
# refused_kind OUT KIND: one count ("" when the kind is not there).
refused_kinds() {
  python3 - "$1" > "$2" <<'PY'
import json, sys
last = [json.loads(l) for l in open(sys.argv[1])][-1]
for k, v in sorted(last["refused_by_kind"].items()):
    print(k, v)
print("total", last["refused"])
PY
}
refused_kind() { awk -v k="$2" '$1 == k { print $2 }' "$1"; }
json_get() { python3 -c "import json,sys; d=json.load(sys.stdin); print(d$1)"; }
