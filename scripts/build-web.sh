#!/usr/bin/env bash
# Builds the browser viewer (clients/web) into clients/web/dist, the static files stance-server
# serves at `/`: installs the exact npm packages of the committed package-lock.json (npm ci,
# skipped when node_modules already matches it), then bundles with Vite. Idempotent; exits
# non-zero with a message on any failure. Needs Node.js >= 18 and npm (Debian: nodejs npm).
set -euo pipefail
web="$(cd "$(dirname "$0")/.." && pwd)/clients/web"

die() {
  echo "build-web: $*" >&2
  exit 1
}

command -v node >/dev/null 2>&1 || die "node is missing (Debian: apt-get install nodejs npm)"
command -v npm >/dev/null 2>&1 || die "npm is missing (Debian: apt-get install npm)"
node_major=$(node -p 'process.versions.node.split(".")[0]')
[ "$node_major" -ge 18 ] || die "Node.js >= 18 needed, found $(node --version)"
[ -f "$web/package-lock.json" ] || die "no $web/package-lock.json"

cd "$web"
# node_modules is reused only if it was installed from this very lockfile.
stamp=node_modules/.stance-lock.sha256
want=$(sha256sum package-lock.json | cut -d' ' -f1)
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
  echo "== build-web: npm ci ($(node --version), npm $(npm --version))"
  npm ci --no-audit --no-fund --loglevel=error || die "npm ci failed"
  echo "$want" >"$stamp"
fi

echo "== build-web: vite build -> clients/web/dist"
npm run --silent build -- --logLevel warn || die "vite build failed"
[ -f dist/index.html ] || die "vite build wrote no dist/index.html"
echo "== build-web: done ($(du -sh dist | cut -f1) in clients/web/dist)"
