#!/usr/bin/env bash
# Create .venv and install the project with its test extras (idempotent), and Mesa's EGL
# (off-screen rendering without a GPU) where the system lacks it and apt can install it.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! ldconfig -p 2>/dev/null | grep -q 'libEGL.so.1'; then
  if command -v apt-get >/dev/null && [ "$(id -u)" = 0 ]; then
    echo "setup: installing Mesa's EGL (libegl1 libegl-mesa0 libgl1-mesa-dri) for rendering"
    apt-get update -qq && apt-get install -y -qq libegl1 libegl-mesa0 libgl1-mesa-dri
  else
    echo "setup: no EGL library found and cannot install it here; sweeps and leaderboards" \
         "work, rendering needs Mesa's EGL (Debian: apt-get install libegl1 libegl-mesa0" \
         "libgl1-mesa-dri)"
  fi
fi
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
.venv/bin/python -m pip install -q --upgrade pip
# with the library versions of the reference archive (constraints-v1.txt): the numbers of
# a sweep are then those the archive holds, on its machine
.venv/bin/python -m pip install -q -c constraints-v1.txt -e ".[test]"
