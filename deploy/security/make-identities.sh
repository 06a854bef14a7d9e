#!/usr/bin/env bash
# DDS Security for one run of the service: a certificate authority, an identity
# (certificate + private key) per process role, the governance and permissions
# documents signed by the permissions CA, and a Cyclone DDS configuration that
# turns on authentication, access control and encryption.
#
#   deploy/security/make-identities.sh RUN_DIR [--run NAME] [--actors N] [--actor-ids "ID ..."]
#                                      [--domain D] [--days N] [--base XML] [--plugins DIR]
#
# Writes RUN_DIR/security/:
#   ca/identity_ca.pem, ca/identity_ca_key.pem         the identity CA (signs the certificates)
#   ca/permissions_ca.pem, ca/permissions_ca_key.pem   the permissions CA (signs the documents)
#   governance.xml, governance.p7s                     what is protected on every topic
#   NAME/cert.pem, NAME/key.pem                        one identity each: learner, actor-<id>, monitor
#   NAME/permissions.xml, NAME/permissions.p7s         what NAME may publish and read
#   cyclonedds.xml                                     --base (default: the loopback one) + security
#
# A process picks its identity with LAW_DDS_IDENTITY (the XML reads it), e.g.
#   CYCLONEDDS_URI=file://$PWD/RUN_DIR/security/cyclonedds.xml LAW_DDS_IDENTITY=actor-0 build/bin/law-actor ...
# and finds the files in LAW_DDS_SECURITY_DIR (default: this RUN_DIR/security).
#
# Permissions (topics law/<run>/<name>, common/wire/topics.h):
#   learner   publishes weights, control, learner_status, and acks in the partitions actor-*; reads
#             trajectories, actor_status, eval_results in the partitions actor-*
#   actor-<id> publishes trajectories, actor_status, eval_results in the partition actor-<id> only (the
#             learner refuses a sample whose writer's partition is not the actor it claims);
#             reads weights, control, and acks in the partition actor-<id> only (its own)
#   monitor   (law top) reads actor_status (actor-*) and learner_status
# everything else is denied. --run is the run name the grants name (default: RUN_DIR's
# name made valid, as deploy/run-local.sh names its runs); it may be a pattern
# ('*' any characters, '?' one), e.g. 'bench_*'. --actors N makes actor-0..actor-<N-1>
# (default 2), --actor-ids adds others (e.g. 100, run-local's evaluation actor).
# --domain D grants domain D only (default: any domain, 0-230).
#
# Idempotent: existing CAs, keys and certificates are kept (identities are only
# added); the documents and the XML are written again from the options given.
set -euo pipefail
SRC=$(cd "$(dirname "$0")/../.." && pwd)

usage() { sed -n '2,35p' "$0"; }
die() { echo "make-identities: $*" >&2; exit 2; }
[ $# -ge 1 ] || { usage >&2; exit 2; }
case "$1" in -h|--help) usage; exit 0 ;; esac
RUN_DIR=$1
shift
RUN=""
ACTORS=2
EXTRA_IDS=""
DOMAIN=""
DAYS=365
BASE=$SRC/deploy/cyclonedds/loopback.xml
PLUGINS=""
while [ $# -gt 0 ]; do
  case "$1" in
    --run) RUN="$2"; shift 2 ;;
    --actors) ACTORS="$2"; shift 2 ;;
    --actor-ids) EXTRA_IDS="$2"; shift 2 ;;
    --domain) DOMAIN="$2"; shift 2 ;;
    --days) DAYS="$2"; shift 2 ;;
    --base) BASE="$2"; shift 2 ;;
    --plugins) PLUGINS="$2"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) die "unknown argument '$1' (see --help)" ;;
  esac
done
command -v openssl > /dev/null || die "openssl is not installed (scripts/setup.sh installs it)"
[[ "$ACTORS" =~ ^[0-9]+$ ]] || die "--actors needs a number, got '$ACTORS'"
[[ "$DAYS" =~ ^[1-9][0-9]*$ ]] || die "--days needs a positive number, got '$DAYS'"
[ -z "$DOMAIN" ] || [[ "$DOMAIN" =~ ^[0-9]+$ && "$DOMAIN" -le 230 ]] || die "--domain needs a DDS domain id 0-230, got '$DOMAIN'"
for id in $EXTRA_IDS; do [[ "$id" =~ ^[0-9]+$ ]] || die "--actor-ids needs numbers, got '$id'"; done
[ -f "$BASE" ] || die "--base $BASE: no such file"
grep -q '</Domain>' "$BASE" || die "--base $BASE: no </Domain> element to add the security settings to"
[ -z "$RUN" ] && RUN=$(basename "$RUN_DIR" | tr -c 'A-Za-z0-9_\n' '_')
# Run names are [A-Za-z0-9_]{1,64} (common/wire/dds.cc); here also the pattern characters * and ?.
[[ "$RUN" =~ ^[A-Za-z0-9_*?]{1,64}$ ]] || die "--run '$RUN': letters, digits, '_' and the patterns '*' and '?' only"

# The security plugins: Debian keeps them out of the library path (libddsc0debian/);
# an upstream install has them beside libddsc, where the bare names resolve.
if [ -z "$PLUGINS" ]; then
  auth=$(dpkg -L libddsc0debian 2> /dev/null | grep '/libdds_security_auth\.so$' | head -1 || true)
  [ -z "$auth" ] && auth=$(ldconfig -p 2> /dev/null | sed -n 's/.*=> \(.*libdds_security_auth\.so\)$/\1/p' | head -1)
  [ -n "$auth" ] || die "no libdds_security_auth.so found (Debian: apt-get install libddsc0debian; or pass --plugins DIR)"
  PLUGINS=$(dirname "$auth")
fi
for p in auth ac crypto; do
  [ -f "$PLUGINS/libdds_security_$p.so" ] || die "--plugins $PLUGINS: no libdds_security_$p.so"
done

mkdir -p "$RUN_DIR/security"
S=$(cd "$RUN_DIR/security" && pwd)
umask 077
mkdir -p "$S/ca"
created=()

# make_ca NAME CN: a self-signed EC P-256 CA (Cyclone takes RSA 2048 or EC prime256v1).
make_ca() {
  [ -f "$S/ca/$1.pem" ] && return
  openssl req -x509 -new -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -sha256 -days $((DAYS + 1)) \
    -subj "/O=law-vln/CN=$2" -keyout "$S/ca/$1_key.pem" -out "$S/ca/$1.pem" 2> "$S/ca/openssl.log" ||
    { cat "$S/ca/openssl.log" >&2; exit 1; }
  created+=("ca/$1.pem")
}
make_ca identity_ca "law-vln identity CA ($RUN)"
make_ca permissions_ca "law-vln permissions CA ($RUN)"
rm -f "$S/ca/openssl.log"

# The subject Cyclone compares with the grant (X509 RFC 2253 order, most specific first).
subject() { openssl x509 -noout -subject -nameopt RFC2253 -in "$S/$1/cert.pem" | sed 's/^subject=//'; }

# make_identity NAME: a key and a certificate signed by the identity CA.
make_identity() {
  local d="$S/$1"
  mkdir -p "$d"
  [ -f "$d/cert.pem" ] && [ -f "$d/key.pem" ] && return
  openssl req -new -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -sha256 \
    -subj "/O=law-vln/OU=$(echo "$RUN" | tr '*?' '..')/CN=$1" -keyout "$d/key.pem" -out "$d/req.csr" 2> "$d/openssl.log" &&
    openssl x509 -req -in "$d/req.csr" -CA "$S/ca/identity_ca.pem" -CAkey "$S/ca/identity_ca_key.pem" \
      -CAcreateserial -sha256 -days "$DAYS" -out "$d/cert.pem" 2>> "$d/openssl.log" ||
    { cat "$d/openssl.log" >&2; exit 1; }
  rm -f "$d/req.csr" "$d/openssl.log" "$S/ca/identity_ca.srl"
  created+=("$1")
}

# sign FILE: S/MIME (multipart/signed, the signer's certificate included) by the permissions CA.
sign() {
  openssl smime -sign -text -in "$1" -out "${1%.xml}.p7s" -signer "$S/ca/permissions_ca.pem" \
    -inkey "$S/ca/permissions_ca_key.pem"
}

if [ -n "$DOMAIN" ]; then
  DOMAINS="<id>$DOMAIN</id>"
else
  DOMAINS="<id_range><min>0</min><max>230</max></id_range>"
fi

# Governance: no unauthenticated participant; every participant must hold a grant
# for the domain; discovery and liveliness encrypted; on every topic reads and
# writes checked against the permissions, the payload encrypted (AES-GCM) and
# the submessages signed (AES-GMAC), so a sample cannot be forged, replayed into
# another writer's stream or read off the wire.
cat > "$S/governance.xml" << XML
<?xml version="1.0" encoding="UTF-8"?>
<!-- law-vln governance (deploy/security/make-identities.sh) -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>$DOMAINS</domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>SIGN</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
XML
sign "$S/governance.xml"

# A day of slack for hosts whose clocks differ.
NOT_BEFORE=$(date -u -d "-1 day" +%Y-%m-%dT%H:%M:%S)
NOT_AFTER=$(date -u -d "+$DAYS days" +%Y-%m-%dT%H:%M:%S)
topics() {  # topics NAME...: <topic> elements of this run
  for t in "$@"; do echo "          <topic>law/$RUN/$t</topic>"; done
}
# permissions NAME CRITERION...: NAME's grant, signed. A CRITERION is
# "publish|subscribe:PARTITION:TOPIC..." (an empty PARTITION: the default one).
permissions() {
  local name="$1" d="$S/$1" rules="" c kind part names
  shift
  for c in "$@"; do
    IFS=: read -r kind part names <<< "$c"
    rules+="        <$kind><topics>
$(topics $names)
        </topics>"
    [ -n "$part" ] && rules+="<partitions><partition>$part</partition></partitions>"
    rules+="</$kind>
"
  done
  cat > "$d/permissions.xml" << XML
<?xml version="1.0" encoding="UTF-8"?>
<!-- law-vln permissions of $name (deploy/security/make-identities.sh) -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$name">
      <subject_name>$(subject "$name")</subject_name>
      <validity><not_before>$NOT_BEFORE</not_before><not_after>$NOT_AFTER</not_after></validity>
      <allow_rule>
        <domains>$DOMAINS</domains>
$rules      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
XML
  sign "$d/permissions.xml"
}

make_identity learner
permissions learner "publish::weights control learner_status" "publish:actor-*:acks" \
  "subscribe:actor-*:trajectories actor_status eval_results"
make_identity monitor
permissions monitor "subscribe:actor-*:actor_status" "subscribe::learner_status"
ids=$(seq 0 $((ACTORS - 1)) 2> /dev/null; for id in $EXTRA_IDS; do echo "$id"; done)
for id in $(echo "$ids" | sort -nu); do
  make_identity "actor-$id"
  permissions "actor-$id" "publish:actor-$id:trajectories actor_status eval_results" "subscribe:actor-$id:acks" \
    "subscribe::weights control"
done

# The configuration: the base transport settings with the security section added
# to its Domain. Cyclone expands \${LAW_DDS_IDENTITY} when a participant is created,
# so one file serves every process of the run.
ID='${LAW_DDS_IDENTITY:?must name this process'"'"'s identity (learner, monitor, actor-N); }'
# Where the files are on the host that reads the XML: this directory, unless
# LAW_DDS_SECURITY_DIR says otherwise (deploy/launch.sh --secure ships each host
# its part of this directory to the run directory's path there).
SD='${LAW_DDS_SECURITY_DIR:-'"$S"'}'
{
  sed -n '/<\/Domain>/q;p' "$BASE" | sed 's|^<CycloneDDS|<!-- '"$(basename "$BASE")"' + DDS Security, written by deploy/security/make-identities.sh -->\n&|'
  cat << XML
    <Security>
      <Authentication>
        <Library path="$PLUGINS/libdds_security_auth.so" initFunction="init_authentication" finalizeFunction="finalize_authentication"/>
        <IdentityCA>file:$SD/ca/identity_ca.pem</IdentityCA>
        <IdentityCertificate>file:$SD/$ID/cert.pem</IdentityCertificate>
        <PrivateKey>file:$SD/$ID/key.pem</PrivateKey>
      </Authentication>
      <AccessControl>
        <Library path="$PLUGINS/libdds_security_ac.so" initFunction="init_access_control" finalizeFunction="finalize_access_control"/>
        <PermissionsCA>file:$SD/ca/permissions_ca.pem</PermissionsCA>
        <Governance>file:$SD/governance.p7s</Governance>
        <Permissions>file:$SD/$ID/permissions.p7s</Permissions>
      </AccessControl>
      <Cryptographic>
        <Library path="$PLUGINS/libdds_security_crypto.so" initFunction="init_crypto" finalizeFunction="finalize_crypto"/>
      </Cryptographic>
    </Security>
XML
  sed -n '/<\/Domain>/,$p' "$BASE"
} > "$S/cyclonedds.xml"
chmod 644 "$S/cyclonedds.xml" "$S"/*.p7s "$S"/*.xml "$S"/ca/*_ca.pem "$S"/*/cert.pem "$S"/*/permissions.*
chmod 755 "$S" "$S"/*/
chmod 700 "$S/ca"

n=$(echo "$ids" | sort -nu | wc -w)
if [ ${#created[@]} -gt 0 ]; then
  echo "make-identities: created ${created[*]}"
fi
echo "make-identities: $S: run '$RUN', identities learner, monitor and $n actor(s) ($(echo $ids | tr ' ' ',')); documents signed; CYCLONEDDS_URI=file://$S/cyclonedds.xml with LAW_DDS_IDENTITY=<identity>"
