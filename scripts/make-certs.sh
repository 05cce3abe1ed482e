#!/usr/bin/env bash
# Test PKI for DDS Security (`--security DIR`): a CA, one identity per role, governance and permissions signed
# with S/MIME by the CA. For test clusters; a real deployment brings its own CA.
#
#   scripts/make-certs.sh DIR [--days N] [--ca-name NAME]
#
# Writes DIR/ca.pem, DIR/ca.key, DIR/governance.xml|.smime and, per role (server worker eval trainer),
# DIR/ROLE/{cert.pem,key.pem,permissions.xml,permissions.smime} (layout read by dds/config.h SecurityConfig).
# Idempotent: an existing CA and existing keys/certificates are kept; the XML documents are re-signed.
set -euo pipefail

usage() { echo "usage: $0 DIR [--days N] [--ca-name NAME]" >&2; exit 2; }
[[ $# -ge 1 ]] || usage
DIR=$1; shift
DAYS=3650
CA_NAME="ans test CA"
while [[ $# -gt 0 ]]; do
  case $1 in
    --days) DAYS=${2:?}; shift 2 ;;
    --ca-name) CA_NAME=${2:?}; shift 2 ;;
    *) usage ;;
  esac
done
command -v openssl >/dev/null || { echo "$0: openssl not found (apt-get install openssl)" >&2; exit 1; }
mkdir -p "$DIR"
umask 077

# Every role may use every ans topic it needs (docs/DDS.md "Topics"); anything else is denied. Learning workers
# (`ans agent --train`, identity worker) publish rollouts to `ans trainer` (identity trainer), which publishes the
# weights they read (docs/LEARNING.md "Trainer"); eval clients may read weights but never feed the trainer.
declare -A PUBLISH SUBSCRIBE
ROLLOUT="ans_rollout_steps ans_rollout_globals ans_rollout_episodes"
PUBLISH[server]="ans_observation ans_observation_* ans_assignment ans_error ans_status ans_metrics"
SUBSCRIBE[server]="ans_step_request ans_control ans_metrics ans_weights"
PUBLISH[worker]="ans_step_request ans_control ans_metrics $ROLLOUT"
SUBSCRIBE[worker]="ans_observation ans_observation_* ans_assignment ans_error ans_status ans_weights"
PUBLISH[eval]="ans_step_request ans_control ans_metrics"
SUBSCRIBE[eval]="ans_observation ans_observation_* ans_assignment ans_error ans_status ans_weights"
PUBLISH[trainer]="ans_weights ans_metrics"
SUBSCRIBE[trainer]="$ROLLOUT ans_metrics"
ROLES="server worker eval trainer"

# ECDSA P-256 / SHA-256: what the builtin PKI-DH plugin supports (RSA 2048 works too, slower handshakes).
new_key() { openssl ecparam -name prime256v1 -genkey -noout -out "$1" 2>/dev/null; }

if [[ ! -f $DIR/ca.pem || ! -f $DIR/ca.key ]]; then
  new_key "$DIR/ca.key"
  openssl req -new -x509 -sha256 -days "$DAYS" -key "$DIR/ca.key" -out "$DIR/ca.pem" \
    -subj "/O=ans/CN=$CA_NAME" -addext "basicConstraints=critical,CA:TRUE" \
    -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature"
fi

sign() {  # sign XML -> SMIME with the CA (Access-Permissions checks the signature against permissions_ca)
  openssl smime -sign -in "$1" -text -out "$2" -signer "$DIR/ca.pem" -inkey "$DIR/ca.key"
}

cat >"$DIR/governance.xml" <<'EOF'
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
sign "$DIR/governance.xml" "$DIR/governance.smime"

# set -f: topic names may be wildcards (ans_observation_*), never file globs.
topics_xml() { local t; set -f; for t in $1; do printf '            <topic>%s</topic>\n' "$t"; done; set +f; }

for role in $ROLES; do
  d=$DIR/$role
  mkdir -p "$d"
  subject="/O=ans/CN=ans-$role"
  if [[ ! -f $d/key.pem || ! -f $d/cert.pem ]]; then
    new_key "$d/key.pem"
    openssl req -new -sha256 -key "$d/key.pem" -out "$d/cert.csr" -subj "$subject"
    openssl x509 -req -sha256 -days "$DAYS" -in "$d/cert.csr" -CA "$DIR/ca.pem" -CAkey "$DIR/ca.key" \
      -CAcreateserial -out "$d/cert.pem" 2>/dev/null
    rm -f "$d/cert.csr"
  fi
  # Fast DDS compares this with the certificate's subject (RFC 2253 order: most specific first).
  now=$(date -u -d "-1 day" +%Y-%m-%dT%H:%M:%S)  # a day back: tolerate clock skew between hosts
  until=$(date -u -d "+$DAYS days" +%Y-%m-%dT%H:%M:%S)
  cat >"$d/permissions.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="ans-$role">
      <subject_name>CN=ans-$role,O=ans</subject_name>
      <validity><not_before>$now</not_before><not_after>$until</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>232</max></id_range></domains>
        <publish>
          <topics>
$(topics_xml "${PUBLISH[$role]}")
          </topics>
        </publish>
        <subscribe>
          <topics>
$(topics_xml "${SUBSCRIBE[$role]}")
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  sign "$d/permissions.xml" "$d/permissions.smime"
done
echo "certificates in $DIR (CA '$CA_NAME'; roles: $ROLES)"
