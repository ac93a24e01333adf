#!/usr/bin/env bash
# Makes sure CMake's FindOpenSSL finds libcrypto's headers (SecOC in clutchd, clutch-plant and
# the C++ tests, docs/SAFETY.md): on a machine without them (CI), installs Debian's libssl-dev
# (needs root). The wheel's extension does not need it.
set -euo pipefail
[ -f /usr/include/openssl/evp.h ] && [ -f /usr/include/openssl/core_names.h ] && exit 0
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq libssl-dev >/dev/null
[ -f /usr/include/openssl/core_names.h ] || { echo "libssl-dev did not install OpenSSL 3 headers" >&2; exit 1; }
