#!/usr/bin/env bash
# make-pki.sh DIR [--production]
#
# Makes the DDS Security artefacts Curb's secure Fast DDS profiles read
# (config/fastdds_secure_loopback.xml reads build/pki/, config/fastdds_secure_production.xml
# reads /etc/curb/pki/). Needs only openssl. Writes only into DIR.
#
#   DIR/identity_ca.pem            Identity CA certificate (CN=Curb Identity CA); signs the identities
#   DIR/permissions_ca.pem         Permissions CA certificate (CN=Curb Permissions CA); signs the
#                                  governance and the permissions documents (a second, separate CA)
#   DIR/governance.xml, .p7s       Governance (plain text, and S/MIME-signed by the permissions CA)
#   DIR/<role>/cert.pem, key.pem   Identity of each role (EC P-256 key, certificate by the identity CA)
#   DIR/<role>/permissions.xml, .p7s  What the role may publish and subscribe (signed)
#       roles: curbd (CN=curbd), planner (CN=planner), monitor (CN=monitor), all O=Curb,C=DE
#   DIR/ca/                        The two CAs' private keys (keep them off the vehicles)
#
# Unless --production is given, also test-only artefacts for the negative tests
# (tests/integration/security_roles_test.cpp):
#   DIR/intruder/                  A complete parallel PKI of an unrelated CA (CN=Intruder CA, used
#                                  as identity and permissions CA) with the same layout: its
#                                  planner/ identity has the real planner's subject name
#                                  (an impersonation attempt) and grants itself every curb topic.
#   DIR/test-only/permissions_ca_bundle.pem  The real permissions CA followed by the intruder CA,
#   DIR/test-only/monitor_forged_permissions.p7s  and a grant of every curb topic to CN=monitor
#                                  signed by the intruder CA: a "rogue monitor" (the real monitor
#                                  identity with self-made permissions) that trusts this bundle
#                                  creates any endpoint locally and accepts curbd, so only curbd's
#                                  own validation can keep it out. Never deploy these.
#
# Validity: certificates and grants from yesterday (clock skew) to 10 years from now.
# Idempotent: when DIR already holds a complete, verifiable set made by this version of the
# script that stays valid for 30 more days, nothing is changed. Otherwise everything is made
# anew (new keys) in a temporary directory inside DIR and moved into place. Concurrent runs on
# the same DIR are serialized with flock(1).
set -euo pipefail

usage() { echo "usage: $0 DIR [--production]" >&2; exit 2; }
[ $# -ge 1 ] || usage
DIR="$1"; shift
PRODUCTION=0
while [ $# -gt 0 ]; do
  case "$1" in
    --production) PRODUCTION=1 ;;
    *) usage ;;
  esac
  shift
done
command -v openssl >/dev/null || { echo "make-pki: openssl is not installed (deploy/install-deps.sh installs it)" >&2; exit 1; }

SCRIPT_PATH="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/$(basename "${BASH_SOURCE[0]}")"
VERSION="$(sha256sum "$SCRIPT_PATH" | cut -c1-16)-p${PRODUCTION}"
mkdir -p "$DIR"
DIR="$(cd "$DIR" && pwd)"
umask 077

# Curb's DDS topics (names as in idl/src/wire.cpp).
T_SCENE="rt/curb/scene"
T_AREA="rt/curb/drivable_area"
T_GRID="rt/curb/drivable_area/grid"
T_GRID_SLICES="rt/curb/drivable_area/grid/t*"  # the later slices (t1, t2, ...)
T_HEALTH="rt/curb/health"
T_CHECK_RQ="rq/curb/check_trajectoriesRequest"
T_CHECK_RR="rr/curb/check_trajectoriesReply"
T_AREA_RQ="rq/curb/get_drivable_areaRequest"
T_AREA_RR="rr/curb/get_drivable_areaReply"
T_DIAGNOSTICS="rt/diagnostics"
T_ROS_GRAPH="ros_discovery_info"
ALL_TOPICS=("$T_SCENE" "$T_AREA" "$T_GRID" "$T_GRID_SLICES" "$T_HEALTH" "$T_CHECK_RQ" "$T_CHECK_RR" "$T_AREA_RQ" "$T_AREA_RR"
            "$T_DIAGNOSTICS" "$T_ROS_GRAPH")
ROLES=(curbd planner monitor)

# publish / subscribe lists per role (space separated)
pub_of() {
  case "$1" in
    curbd) echo "$T_AREA $T_GRID $T_GRID_SLICES $T_HEALTH $T_CHECK_RR $T_AREA_RR $T_DIAGNOSTICS $T_ROS_GRAPH" ;;
    planner) echo "$T_SCENE $T_CHECK_RQ $T_AREA_RQ" ;;
    monitor) echo "" ;;
    everything) echo "${ALL_TOPICS[*]}" ;;
  esac
}
sub_of() {
  case "$1" in
    curbd) echo "$T_SCENE $T_CHECK_RQ $T_AREA_RQ" ;;
    planner) echo "$T_CHECK_RR $T_AREA_RR $T_AREA $T_GRID $T_GRID_SLICES $T_HEALTH $T_DIAGNOSTICS $T_ROS_GRAPH" ;;
    monitor) echo "$T_AREA $T_GRID $T_GRID_SLICES $T_HEALTH $T_DIAGNOSTICS $T_ROS_GRAPH" ;;
    everything) echo "${ALL_TOPICS[*]}" ;;
  esac
}

expected_files() {
  local d="$1"
  echo "$d/identity_ca.pem $d/permissions_ca.pem $d/governance.xml $d/governance.p7s $d/ca/identity_ca.key $d/ca/permissions_ca.key"
  for r in "${ROLES[@]}"; do echo "$d/$r/cert.pem $d/$r/key.pem $d/$r/permissions.xml $d/$r/permissions.p7s"; done
  if [ "$PRODUCTION" = 0 ]; then
    echo "$d/intruder/identity_ca.pem $d/intruder/permissions_ca.pem $d/intruder/governance.p7s"
    echo "$d/intruder/planner/cert.pem $d/intruder/planner/key.pem $d/intruder/planner/permissions.p7s"
    echo "$d/test-only/permissions_ca_bundle.pem $d/test-only/monitor_forged_permissions.p7s"
  fi
}

# True when DIR holds a complete set by this script version, valid for 30 more days.
up_to_date() {
  [ -f "$DIR/.make-pki.stamp" ] && [ "$(cat "$DIR/.make-pki.stamp")" = "$VERSION" ] || return 1
  for f in $(expected_files "$DIR"); do [ -s "$f" ] || return 1; done
  for r in "${ROLES[@]}"; do
    openssl verify -CAfile "$DIR/identity_ca.pem" "$DIR/$r/cert.pem" >/dev/null 2>&1 || return 1
    openssl x509 -in "$DIR/$r/cert.pem" -noout -checkend $((30 * 86400)) >/dev/null 2>&1 || return 1
    openssl smime -verify -in "$DIR/$r/permissions.p7s" -CAfile "$DIR/permissions_ca.pem" -out /dev/null \
      >/dev/null 2>&1 || return 1
  done
  openssl smime -verify -in "$DIR/governance.p7s" -CAfile "$DIR/permissions_ca.pem" -out /dev/null >/dev/null 2>&1 || return 1
  return 0
}

START_DATE="$(date -u -d 'yesterday' +%Y%m%d%H%M%SZ)"
END_DATE="$(date -u -d '+10 years' +%Y%m%d%H%M%SZ)"
XML_NOT_BEFORE="$(date -u -d 'yesterday' +%Y-%m-%dT%H:%M:%S)"
XML_NOT_AFTER="$(date -u -d '+10 years' +%Y-%m-%dT%H:%M:%S)"

# openssl ca needs a configuration and a database; both live in the work directory.
write_ca_config() {
  local work="$1"
  cat >"$work/openssl.cnf" <<EOF
[ ca ]
default_ca = curb_ca
[ curb_ca ]
database = $work/index.txt
serial = $work/serial
new_certs_dir = $work/newcerts
default_md = sha256
policy = policy_any
unique_subject = no
copy_extensions = none
email_in_dn = no
[ policy_any ]
countryName = optional
organizationName = optional
organizationalUnitName = optional
commonName = supplied
[ req ]
distinguished_name = req_dn
prompt = no
[ req_dn ]
CN = unused
[ v3_ca ]
basicConstraints = critical, CA:true
keyUsage = critical, keyCertSign, cRLSign, digitalSignature
subjectKeyIdentifier = hash
authorityKeyIdentifier = keyid:always
[ v3_identity ]
basicConstraints = critical, CA:false
keyUsage = critical, digitalSignature, keyAgreement
subjectKeyIdentifier = hash
authorityKeyIdentifier = keyid:always
EOF
  : >"$work/index.txt"
  echo 1000 >"$work/serial"
  mkdir -p "$work/newcerts"
}

new_key() { openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 -out "$1" 2>/dev/null; }

# make_ca WORK KEY CERT SUBJECT
make_ca() {
  local work="$1" key="$2" cert="$3" subj="$4"
  new_key "$key"
  openssl req -new -key "$key" -subj "$subj" -config "$work/openssl.cnf" -out "$work/req.csr"
  openssl ca -batch -notext -selfsign -config "$work/openssl.cnf" -keyfile "$key" -in "$work/req.csr" \
    -startdate "$START_DATE" -enddate "$END_DATE" -extensions v3_ca -out "$cert" 2>/dev/null
}

# make_identity WORK CA_CERT CA_KEY KEY CERT SUBJECT
make_identity() {
  local work="$1" ca_cert="$2" ca_key="$3" key="$4" cert="$5" subj="$6"
  new_key "$key"
  openssl req -new -key "$key" -subj "$subj" -config "$work/openssl.cnf" -out "$work/req.csr"
  openssl ca -batch -notext -config "$work/openssl.cnf" -cert "$ca_cert" -keyfile "$ca_key" -in "$work/req.csr" \
    -startdate "$START_DATE" -enddate "$END_DATE" -extensions v3_identity -out "$cert" 2>/dev/null
}

# sign IN OUT CA_CERT CA_KEY: S/MIME (clear text) signature as DDS Security expects.
sign() { openssl smime -sign -text -in "$1" -out "$2" -signer "$3" -inkey "$4"; }

# governance OUT
governance() {
  local out="$1"
  {
    cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- Curb governance (OMG DDS Security 1.1). Made by deploy/security/make-pki.sh. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range><min>0</min><max>232</max></id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
      <topic_access_rules>
EOF
    for t in "${ALL_TOPICS[@]}"; do
      cat <<EOF
        <topic_rule>
          <topic_expression>$t</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
EOF
    done
    cat <<EOF
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
  } >"$out"
}

# permissions OUT GRANT_NAME SUBJECT_DN ROLE_FOR_TOPICS
permissions() {
  local out="$1" name="$2" dn="$3" role="$4"
  local pub sub
  pub="$(pub_of "$role")"
  sub="$(sub_of "$role")"
  {
    cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- Curb permissions of $name (OMG DDS Security 1.1). Made by deploy/security/make-pki.sh. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$name">
      <subject_name>$dn</subject_name>
      <validity>
        <not_before>$XML_NOT_BEFORE</not_before>
        <not_after>$XML_NOT_AFTER</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id_range><min>0</min><max>232</max></id_range>
        </domains>
EOF
    if [ -n "$pub" ]; then
      echo "        <publish>"
      echo "          <topics>"
      set -f  # topic names with wildcards (the grid slices' t*) are not file patterns
      for t in $pub; do echo "            <topic>$t</topic>"; done
      set +f
      echo "          </topics>"
      echo "        </publish>"
    fi
    if [ -n "$sub" ]; then
      echo "        <subscribe>"
      echo "          <topics>"
      set -f
      for t in $sub; do echo "            <topic>$t</topic>"; done
      set +f
      echo "          </topics>"
      echo "        </subscribe>"
    fi
    cat <<EOF
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  } >"$out"
}

dn_of() { echo "CN=$1,O=Curb,C=DE"; }       # as Fast DDS prints the subject (RFC 2253 order)
subj_of() { echo "/C=DE/O=Curb/CN=$1"; }    # as openssl -subj takes it

make_all() {
  local out="$1"
  local work="$out/.work"
  mkdir -p "$work" "$out/ca"
  write_ca_config "$work"
  make_ca "$work" "$out/ca/identity_ca.key" "$out/identity_ca.pem" "$(subj_of 'Curb Identity CA')"
  make_ca "$work" "$out/ca/permissions_ca.key" "$out/permissions_ca.pem" "$(subj_of 'Curb Permissions CA')"
  governance "$out/governance.xml"
  sign "$out/governance.xml" "$out/governance.p7s" "$out/permissions_ca.pem" "$out/ca/permissions_ca.key"
  for r in "${ROLES[@]}"; do
    mkdir -p "$out/$r"
    make_identity "$work" "$out/identity_ca.pem" "$out/ca/identity_ca.key" "$out/$r/key.pem" "$out/$r/cert.pem" \
      "$(subj_of "$r")"
    permissions "$out/$r/permissions.xml" "$r" "$(dn_of "$r")" "$r"
    sign "$out/$r/permissions.xml" "$out/$r/permissions.p7s" "$out/permissions_ca.pem" "$out/ca/permissions_ca.key"
  done
  if [ "$PRODUCTION" = 0 ]; then
    # An unrelated trust domain, laid out like the real one (so that a profile pointing at
    # DIR/intruder/ instead of DIR/ is a complete, locally valid secure participant).
    local i="$out/intruder"
    mkdir -p "$i/ca" "$i/planner"
    write_ca_config "$work"
    make_ca "$work" "$i/ca/intruder_ca.key" "$i/identity_ca.pem" "$(subj_of 'Intruder CA')"
    cp "$i/identity_ca.pem" "$i/permissions_ca.pem"
    governance "$i/governance.xml"
    sign "$i/governance.xml" "$i/governance.p7s" "$i/permissions_ca.pem" "$i/ca/intruder_ca.key"
    make_identity "$work" "$i/identity_ca.pem" "$i/ca/intruder_ca.key" "$i/planner/key.pem" "$i/planner/cert.pem" \
      "$(subj_of planner)"
    permissions "$i/planner/permissions.xml" planner "$(dn_of planner)" everything
    sign "$i/planner/permissions.xml" "$i/planner/permissions.p7s" "$i/permissions_ca.pem" "$i/ca/intruder_ca.key"
    mkdir -p "$out/test-only"
    cat "$out/permissions_ca.pem" "$i/permissions_ca.pem" >"$out/test-only/permissions_ca_bundle.pem"
    permissions "$out/test-only/monitor_forged_permissions.xml" monitor "$(dn_of monitor)" everything
    sign "$out/test-only/monitor_forged_permissions.xml" "$out/test-only/monitor_forged_permissions.p7s" \
      "$i/permissions_ca.pem" "$i/ca/intruder_ca.key"
  fi
  rm -rf "$work"
  # Certificates, CAs and documents are public; the keys stay 0600.
  find "$out" -type d -exec chmod 0755 {} +
  find "$out" -type f -exec chmod 0644 {} +
  find "$out" -name '*.key' -exec chmod 0600 {} +
  find "$out" -name 'key.pem' -exec chmod 0600 {} +
  echo "$VERSION" >"$out/.make-pki.stamp"
}

exec 9>"$DIR/.make-pki.lock"
flock 9
if up_to_date; then
  echo "make-pki: $DIR is up to date"
  exit 0
fi
TMP="$(mktemp -d "$DIR/.new.XXXXXX")"
trap 'rm -rf "$TMP"' EXIT
make_all "$TMP"
# Replace the previous set (only what this script makes).
rm -rf "$DIR/ca" "$DIR/curbd" "$DIR/planner" "$DIR/monitor" "$DIR/intruder" "$DIR/test-only"
rm -f "$DIR/identity_ca.pem" "$DIR/permissions_ca.pem" "$DIR/governance.xml" "$DIR/governance.p7s" "$DIR/.make-pki.stamp"
for f in "$TMP"/* "$TMP/.make-pki.stamp"; do mv "$f" "$DIR/"; done
chmod 0755 "$DIR"
echo "make-pki: wrote $DIR (identity CA, permissions CA, governance, identities: ${ROLES[*]}$([ "$PRODUCTION" = 0 ] && echo '; test-only: intruder, rogue monitor'))"
