#!/usr/bin/env bash
# The system C compiler for the exported controller code (inclpv.export_c; its test and
# benchmark): gcc, installed from apt when missing (needs root); prints the compiler's path.
set -euo pipefail
if command -v gcc >/dev/null; then command -v gcc; exit 0; fi
[ "$(id -u)" = 0 ] || { echo "cc.sh: installing gcc needs root (apt-get)" >&2; exit 1; }
command -v apt-get >/dev/null || { echo "cc.sh: no apt-get: install a C compiler (gcc) by hand" >&2; exit 1; }
apt-get update -qq >/dev/null || { echo "cc.sh: apt-get update failed" >&2; exit 1; }
DEBIAN_FRONTEND=noninteractive apt-get install -y -qq gcc libc6-dev >/dev/null \
    || { echo "cc.sh: apt-get install gcc failed" >&2; exit 1; }
command -v gcc
