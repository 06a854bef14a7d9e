#!/usr/bin/env bash
# Paper-size weights (28 MB, one sample) reach a reader that joins after they
# were published (transient-local, keep-last 1), through the shipped loopback
# configuration, in a separate process; then a second, newer version replaces
# them for the next late joiner.
# Usage: late_joiner_test.sh WIRE_CHECK SOURCE_DIR
set -u
CHECK="$1"
export CYCLONEDDS_URI="file://$2/deploy/cyclonedds/loopback.xml"
DIR=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; rm -rf "$DIR"; }
trap cleanup EXIT
fail=0
check() { if eval "$2"; then echo "ok: $1"; else echo "FAILED: $1"; fail=1; fi; }
ARGS=(--domain 41 --run "late_joiner_$$")

wait_for() {  # FILE PATTERN SECONDS
  for _ in $(seq 1 $(($3 * 10))); do grep -q "$2" "$1" 2>/dev/null && return 0; sleep 0.1; done
  return 1
}

"$CHECK" "${ARGS[@]}" publish-weights --bytes 28000000 --version 3 --hold 120 > "$DIR/pub.txt" 2>&1 &
pids+=($!)
check "publisher wrote the 28 MB sample" "wait_for $DIR/pub.txt published 60"
sleep 1  # the reader joins after the write
timeout 90 "$CHECK" "${ARGS[@]}" read-weights --timeout 60 > "$DIR/read.txt" 2>&1
rc=$?
cat "$DIR/pub.txt" "$DIR/read.txt"
pub_crc=$(sed -n 's/.*crc \([0-9a-f]*\).*/\1/p' "$DIR/pub.txt")
check "late reader exits 0" "[ $rc -eq 0 ]"
check "late reader got version 3, all 28000000 bytes, same CRC" \
  "grep -q 'weights version 3 bytes 28000000 crc $pub_crc verified' $DIR/read.txt"

# A newer version from a second writer: the next late joiner sees the newest
# per writer; with the first writer gone only version 4 remains.
kill "${pids[0]}"; wait "${pids[0]}" 2>/dev/null
"$CHECK" "${ARGS[@]}" publish-weights --bytes 1000 --version 4 --hold 60 > "$DIR/pub2.txt" 2>&1 &
pids+=($!)
check "second publisher wrote" "wait_for $DIR/pub2.txt published 30"
timeout 60 "$CHECK" "${ARGS[@]}" read-weights --timeout 30 > "$DIR/read2.txt" 2>&1
check "late reader gets version 4" "grep -q 'weights version 4 bytes 1000 .* verified' $DIR/read2.txt"

# A reader on another run name sees nothing.
timeout 30 "$CHECK" --domain 41 --run "other_run_$$" read-weights --timeout 3 > "$DIR/other.txt" 2>&1
check "another run name sees no weights" "grep -q 'no weights on law/other_run_$$/weights' $DIR/other.txt"
[ $fail -eq 0 ] && echo "late_joiner_test: all checks passed"
exit $fail
