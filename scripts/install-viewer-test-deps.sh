#!/usr/bin/env bash
# What the viewer's browser test (tests/viewer/viewer_browser_test.js) and `assemble plan
# --snapshots` need beyond scripts/install-deps.sh: Debian's Chromium, and npm playwright-core in
# BUILD_DIR/web/node_modules (default build/web). Idempotent. Run as root (or with sudo) for apt.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir="${1:-build}"
if ! dpkg-query -W -f='${Status}' chromium 2>/dev/null | grep -q "install ok installed"; then
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  echo "install-viewer-test-deps: installing chromium"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq chromium
fi
if ! command -v node > /dev/null || ! command -v npm > /dev/null; then
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq nodejs npm
fi
if [ ! -f "$build_dir/web/node_modules/playwright-core/package.json" ]; then
  mkdir -p "$build_dir/web"
  echo "install-viewer-test-deps: npm install playwright-core into $build_dir/web"
  (cd "$build_dir/web" && { [ -f package.json ] || npm init -y > /dev/null; } &&
     npm install --no-audit --no-fund --silent playwright-core@1.66.0)
fi
echo "install-viewer-test-deps: done"
