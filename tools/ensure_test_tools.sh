#!/usr/bin/env bash
# Makes sure the programs the deploy-unit tests run are installed (tests/python/test_deploy_unit.py:
# `systemd-analyze security --offline` and `syscall-filter` from Debian's systemd, strace for the
# system calls clutchd makes, setpriv from util-linux to run clutchd as the unit's user), so that
# those tests run in CI instead of skipping. Installs the missing packages with apt-get when run
# as root (`apt-get update` first); otherwise says which are missing and leaves them (the tests
# then skip, naming what they need). systemd is installed as a package only: nothing here starts
# it, and `systemd-analyze --offline` needs no running systemd (it works in a container).
set -euo pipefail
declare -A package=([systemd-analyze]=systemd [strace]=strace [setpriv]=util-linux)
missing=()
for cmd in systemd-analyze strace setpriv; do
  command -v "$cmd" >/dev/null 2>&1 || missing+=("${package[$cmd]}")
done
[ ${#missing[@]} -eq 0 ] && exit 0
if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null 2>&1; then
  echo "tools/ensure_test_tools.sh: missing ${missing[*]} (apt-get install ${missing[*]}): the deploy-unit tests will skip" >&2
  exit 0
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends -o DPkg::Lock::Timeout=600 "${missing[@]}" >/dev/null
echo "installed ${missing[*]}"
