#!/usr/bin/env bash
# Debian's Chromium for the real-browser notebook test (make test-browser): installed from
# apt when missing (needs root); prints the browser's path.
set -euo pipefail
for candidate in chromium chromium-browser; do
    if command -v "$candidate" >/dev/null; then command -v "$candidate"; exit 0; fi
done
[ "$(id -u)" = 0 ] || { echo "chromium.sh: installing chromium needs root (apt-get)" >&2; exit 1; }
command -v apt-get >/dev/null || { echo "chromium.sh: no apt-get: install Chromium by hand" >&2; exit 1; }
apt-get update -qq >/dev/null || { echo "chromium.sh: apt-get update failed" >&2; exit 1; }
DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null \
    || { echo "chromium.sh: apt-get install chromium failed" >&2; exit 1; }
command -v chromium
