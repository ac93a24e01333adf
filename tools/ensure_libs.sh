#!/usr/bin/env bash
# Makes sure the third-party libraries of the C++ tree are installed (cmake/ThirdParty.cmake):
# the header-only CLI11 and nlohmann-json, and OpenSSL 3's libcrypto (SecOC in clutchd and
# clutch-plant, docs/SAFETY.md) from Debian's packages, installed when missing (needs root;
# `apt-get update` first). toml++ is not among them: every build uses the copy in third_party/
# (Debian's 3.3.0 has undefined behaviour on malformed text, third_party/tomlplusplus/README.md).
set -euo pipefail
declare -A header=([libcli11-dev]=CLI/CLI.hpp [nlohmann-json3-dev]=nlohmann/json.hpp
                   [libssl-dev]=openssl/core_names.h)
missing=()
for pkg in libcli11-dev nlohmann-json3-dev libssl-dev; do
  [ -f "/usr/include/${header[$pkg]}" ] || missing+=("$pkg")
done
[ ${#missing[@]} -eq 0 ] && exit 0
if [ "$(id -u)" != 0 ]; then
  echo "missing ${missing[*]}: install them (apt-get install ${missing[*]}) or run this script as root" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq -o DPkg::Lock::Timeout=600 "${missing[@]}" >/dev/null
echo "installed ${missing[*]}"
