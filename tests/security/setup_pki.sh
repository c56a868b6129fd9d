#!/usr/bin/env bash
# Test PKIs for tests/security (never committed, made fresh in the build tree):
#   OUT/pki     the graph's PKI (deploy/security/make-pki.sh) plus two test identities:
#               iwm_intruder (may only subscribe to container status) and iwm_forger (may
#               nothing); iwm_monitor (read-only) is part of every PKI
#   OUT/rogue   a second, untrusted PKI (its own identity and permissions CAs) with an
#               "iwm_scheduler" impostor and an iwm_forger allowed everything
#   OUT/forger  iwm_forger's valid identity from OUT/pki with the rogue permissions CA,
#               governance and all-allowing permissions: forged permissions
#   setup_pki.sh OUT
set -euo pipefail
out="$1"
make_pki="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../deploy/security" && pwd)/make-pki.sh"
rm -rf "$out/pki" "$out/rogue" "$out/forger"
"$make_pki" --out "$out/pki" --days 2 --tool "iwm_intruder:iwm/greenhouse/container_status:" \
  --tool "iwm_forger::"
"$make_pki" --out "$out/rogue" --days 2 --tool "iwm_forger:*:*" --only iwm_scheduler,iwm_forger
cp -r "$out/rogue" "$out/forger"
rm -f "$out/forger/identities/iwm_scheduler."*
cp "$out/pki/identities/iwm_forger.pem" "$out/pki/identities/iwm_forger.key" "$out/forger/identities/"
cp "$out/pki/ca/identity_ca.pem" "$out/forger/ca/identity_ca.pem"
rm -f "$out/forger/ca/identity_ca.key"
"$make_pki" --out "$out/forger" --profiles-only
# Sanity: the forger's certificate is valid for the graph, its permissions are not.
openssl verify -CAfile "$out/pki/ca/identity_ca.pem" "$out/forger/identities/iwm_forger.pem"
if openssl smime -verify -in "$out/forger/permissions/iwm_forger.p7s" -text \
     -CAfile "$out/pki/ca/permissions_ca.pem" -out /dev/null 2>/dev/null; then
  echo "setup_pki: forged permissions verify against the real permissions CA" >&2
  exit 1
fi
echo "setup_pki: ok"
