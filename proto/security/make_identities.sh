#!/bin/sh
# Throwaway DDS Security material for a Quell domain, for tests and trials (not for production:
# the CA key lies beside what it signs). Usage: make_identities.sh OUT_DIR [NAME...]
#
# Makes OUT_DIR/ca/{ca.pem,ca_key.pem} (a new CA), OUT_DIR/governance.p7s (governance.xml signed
# by it) and, for each NAME (default: service controller), OUT_DIR/NAME/ with what
# `quell serve --dds-security DIR` and `quell-controller --dds-security DIR` read:
#   identity_ca.pem, identity.pem, identity_key.pem   authentication (builtin.PKI-DH)
#   permissions_ca.pem, governance.p7s, permissions.p7s   access control (builtin.Access-Permissions)
# NAME's certificate subject is CN=quell-NAME; its permissions allow publishing and subscribing
# quell/* on domains 0-232. Run twice with two OUT_DIRs for identities of two unrelated CAs.
set -eu
[ $# -ge 1 ] || { echo "usage: $0 OUT_DIR [NAME...]" >&2; exit 2; }
out=$1
shift
[ $# -ge 1 ] || set -- service controller
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out/ca"
ca="$out/ca/ca.pem"
ca_key="$out/ca/ca_key.pem"
new_key() { openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 -out "$1" 2>/dev/null; }

new_key "$ca_key"
openssl req -x509 -new -key "$ca_key" -subj "/CN=Quell throwaway CA $(date +%s)" -days 3650 \
  -sha256 -out "$ca" 2>/dev/null
sign() { openssl smime -sign -in "$1" -text -out "$2" -signer "$ca" -inkey "$ca_key"; }
sign "$here/governance.xml" "$out/governance.p7s"

for name in "$@"; do
  dir="$out/$name"
  mkdir -p "$dir"
  new_key "$dir/identity_key.pem"
  openssl req -new -key "$dir/identity_key.pem" -subj "/CN=quell-$name" -out "$dir/identity.csr" \
    2>/dev/null
  openssl x509 -req -in "$dir/identity.csr" -CA "$ca" -CAkey "$ca_key" -CAcreateserial \
    -CAserial "$out/ca/ca.srl" -days 3650 -sha256 -out "$dir/identity.pem" 2>/dev/null
  rm "$dir/identity.csr"
  cp "$ca" "$dir/identity_ca.pem"
  cp "$ca" "$dir/permissions_ca.pem"
  cp "$out/governance.p7s" "$dir/governance.p7s"
  cat >"$dir/permissions.xml" <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170801/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="quell-$name">
      <subject_name>CN=quell-$name</subject_name>
      <validity>
        <not_before>2020-01-01T00:00:00</not_before>
        <not_after>2100-01-01T00:00:00</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id_range>
            <min>0</min>
            <max>232</max>
          </id_range>
        </domains>
        <publish>
          <topics>
            <topic>quell/*</topic>
          </topics>
        </publish>
        <subscribe>
          <topics>
            <topic>quell/*</topic>
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
XML
  sign "$dir/permissions.xml" "$dir/permissions.p7s"
done
