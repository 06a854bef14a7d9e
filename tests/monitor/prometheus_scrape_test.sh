#!/usr/bin/env bash
# A real Prometheus server (Debian's /usr/bin/prometheus) scrapes the learner's
# endpoint process (law-metrics-exporter, serving the newest line of a metrics
# file) every second, and its query API returns the gauges with their values
# and labels. Kills only the processes it started.
# Usage: prometheus_scrape_test.sh PATH/TO/law-metrics-exporter
set -u
EXPORTER="$1"
PROMETHEUS="${PROMETHEUS:-/usr/bin/prometheus}"
DIR=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; wait "$p" 2>/dev/null; done
  rm -rf "$DIR"
}
trap cleanup EXIT
fail=0
check() { if eval "$2"; then echo "ok: $1"; else echo "FAILED: $1"; fail=1; fi; }
[ -x "$PROMETHEUS" ] || { echo "FAILED: no $PROMETHEUS (scripts/setup.sh installs the prometheus package)"; exit 1; }

# The learner's endpoint process, serving the newest line of a metrics file.
echo '{"t": 1.0, "iteration": 2, "beta": 0.5}' > "$DIR/learner.jsonl"
echo '{"t": 1.5, "iteration": 3, "beta": 0.25, "phase": "train", "actors": {"3": {"steps_per_s": 12.5}}}' >> "$DIR/learner.jsonl"
EXPORTER_PORT=""
for p in $(seq 19600 19619); do  # below the ephemeral range, used by no other test
  if ! (exec 3<> "/dev/tcp/127.0.0.1/$p") 2> /dev/null; then EXPORTER_PORT=$p; break; fi
done
[ -n "$EXPORTER_PORT" ] || { echo "FAILED: no free port in 19600-19619"; exit 1; }
"$EXPORTER" --file "$DIR/learner.jsonl" --bind "127.0.0.1:$EXPORTER_PORT" > "$DIR/exporter.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do curl -sf "http://127.0.0.1:$EXPORTER_PORT/metrics" | grep -q '^law_beta' && break; sleep 0.1; done
check "the exporter serves law_beta itself" "curl -sf http://127.0.0.1:$EXPORTER_PORT/metrics | grep -qx 'law_beta 0.25'"

# Prometheus's port: the first free one in a range no other test uses.
PROM_PORT=""
for p in $(seq 39464 39483); do
  if ! (exec 3<> "/dev/tcp/127.0.0.1/$p") 2> /dev/null; then PROM_PORT=$p; break; fi
done
[ -n "$PROM_PORT" ] || { echo "FAILED: no free port in 39464-39483"; exit 1; }
cat > "$DIR/prometheus.yml" <<YAML
global: {scrape_interval: 1s, evaluation_interval: 1s}
scrape_configs:
  - job_name: law
    static_configs: [{targets: ['127.0.0.1:$EXPORTER_PORT']}]
YAML
"$PROMETHEUS" --config.file="$DIR/prometheus.yml" --storage.tsdb.path="$DIR/tsdb" \
  --web.listen-address="127.0.0.1:$PROM_PORT" > "$DIR/prometheus.log" 2>&1 &
pids+=($!)

query() { curl -sf -G "http://127.0.0.1:$PROM_PORT/api/v1/query" --data-urlencode "query=$1"; }
# The sample's value as Prometheus returns it: "value":[<time>,"<value>"].
value_of() { query "$1" | grep -oE '"value":\[[0-9.]+,"[^"]*"\]' | sed -E 's/.*,"([^"]*)"\]/\1/'; }
answer=""
for _ in $(seq 60); do  # 30 s
  answer=$(query 'law_actor_steps_per_s{actor="3"}')
  echo "$answer" | grep -q '"value"' && break
  sleep 0.5
done
if ! echo "$answer" | grep -q '"value"'; then
  echo "FAILED: Prometheus had no law_actor_steps_per_s after 30 s; its log:"
  tail -20 "$DIR/prometheus.log"
  exit 1
fi
check "law_actor_steps_per_s{actor=\"3\"} is 12.5" "[ \"\$(value_of 'law_actor_steps_per_s{actor=\"3\"}')\" = 12.5 ]"
check "the sample carries actor=\"3\" and job=\"law\"" \
  "echo '$answer' | grep -q '\"actor\":\"3\"' && echo '$answer' | grep -q '\"job\":\"law\"'"
check "law_iteration is 3" "[ \"\$(value_of law_iteration)\" = 3 ]"
check "law_beta is 0.25" "[ \"\$(value_of law_beta)\" = 0.25 ]"
check "no law_t (Prometheus stamps its own time)" "[ -z \"\$(value_of law_t)\" ]"
check "no series for an actor that does not exist" "[ -z \"\$(value_of 'law_actor_steps_per_s{actor=\"4\"}')\" ]"
check "the target is up" "[ \"\$(value_of 'up{job=\"law\"}')\" = 1 ]"
[ $fail -eq 0 ] || exit 1
echo "prometheus_scrape_test: all checks passed"
