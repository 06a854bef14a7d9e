# Sourced by the security tests after tests/service/lib.sh (BIN, SRC, DIR,
# start, wait_exit, check, ...). Gives: identities RUN_DIR ARGS... (runs
# deploy/security/make-identities.sh), $(as SECDIR IDENTITY) CMD... (CMD with
# that run's secure XML and identity: an env command, so start's pid is CMD's),
# $(plain) CMD... (the plain loopback XML); paths must have no spaces;
# run_id RUN_DIR, and skips the test (exit 77) when the machine has no openssl
# or no Cyclone security plugins.
MAKE_IDENTITIES="$SRC/deploy/security/make-identities.sh"
WIRE="$BIN/law-wire-check"
SKIP=77
command -v openssl > /dev/null || { echo "SKIP: openssl is not installed (scripts/setup.sh installs it)"; exit $SKIP; }
if ! dpkg -L libddsc0debian 2> /dev/null | grep -q 'libdds_security_auth\.so$' &&
  ! ldconfig -p 2> /dev/null | grep -q libdds_security_auth.so; then
  echo "SKIP: no Cyclone DDS security plugins (libdds_security_auth.so; Debian: libddsc0debian)"
  exit $SKIP
fi

identities() {
  local out="$DIR/make-identities-$(basename "$1").log"
  "$MAKE_IDENTITIES" "$@" > "$out" 2>&1 || { cat "$out"; echo "FAILED: make-identities $*"; exit 1; }
}
as() { echo "env CYCLONEDDS_URI=file://$1/cyclonedds.xml LAW_DDS_IDENTITY=$2"; }
plain() { echo "env CYCLONEDDS_URI=file://$SRC/deploy/cyclonedds/loopback.xml LAW_DDS_IDENTITY="; }
run_id() { python3 -c "import json; print(json.load(open('$1/run.json'))['run_id'])"; }
