#!/usr/bin/env bash
# The viewer's browser test (meson test browser-viewer): installs
# playwright-core from the lockfile beside this script into the build folder
# (once; again when the lockfile changes), then runs viewer.test.mjs with the
# system's Chromium. Skips (77) only when there is no Chromium or no Node.js.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
: "${PPD_BROWSER_DEPS:?PPD_BROWSER_DEPS (where node_modules goes) is not set}"

# Debian's own interpreter first, as scripts/dev.sh installs it.
node=""
for candidate in /usr/bin/node "$(command -v node || true)" "$(command -v nodejs || true)"; do
  if [ -n "$candidate" ] && [ -x "$candidate" ]; then node=$candidate; break; fi
done
chromium=""
for candidate in "${PPD_CHROMIUM:-}" /usr/bin/chromium "$(command -v chromium || true)" "$(command -v chromium-browser || true)"; do
  if [ -n "$candidate" ] && [ -x "$candidate" ]; then chromium=$candidate; break; fi
done
if [ -z "$node" ]; then echo "SKIP: no Node.js (Debian package nodejs; scripts/dev.sh installs it)"; exit 77; fi
if [ -z "$chromium" ]; then echo "SKIP: no Chromium (Debian package chromium; scripts/dev.sh installs it)"; exit 77; fi

npm_cli=$(command -v npm || true)
if [ -z "$npm_cli" ]; then echo "FAIL: Node.js is there but npm is not (Debian package npm)"; exit 1; fi

mkdir -p "$PPD_BROWSER_DEPS"
# npm ci wipes and reinstalls: only when the lockfile is new or changed.
if ! cmp -s "$here/package-lock.json" "$PPD_BROWSER_DEPS/package-lock.json" ||
   [ ! -f "$PPD_BROWSER_DEPS/node_modules/playwright-core/package.json" ]; then
  cp "$here/package.json" "$here/package-lock.json" "$PPD_BROWSER_DEPS/"
  echo "installing playwright-core into $PPD_BROWSER_DEPS (npm ci)"
  # No browser download: the tests use the system's Chromium.
  PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 "$npm_cli" ci --prefix "$PPD_BROWSER_DEPS" --no-audit --no-fund --ignore-scripts
fi

export PPD_CHROMIUM="$chromium"
exec "$node" "$here/viewer.test.mjs"
