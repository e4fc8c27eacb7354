#!/usr/bin/env bash
# Screenshot a results folder's report page in headless Chromium (Debian: apt-get install
# chromium). Usage: scripts/screenshot_report.sh DIR [OUT.png] [HEIGHT]
set -euo pipefail
dir=$(realpath "$1")
out=${2:-$dir/index.png}
height=${3:-4000}
profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
  --disable-background-networking --disable-component-update --disable-sync \
  --user-data-dir="$profile" --hide-scrollbars --window-size=1280,"$height" \
  --screenshot="$out" "file://$dir/index.html" 2>/dev/null
echo "$out"
