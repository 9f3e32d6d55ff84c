#!/usr/bin/env bash
# Fetches the pinned three.js from the npm registry and checks (or, with
# --update, replaces) the copies in third_party/three that the map page embeds.
set -euo pipefail
version=0.170.0
root="$(cd "$(dirname "$0")/.." && pwd)"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
(cd "$tmp" && npm pack --silent "three@$version" > /dev/null && tar xzf "three-$version.tgz")
status=0
for pair in build/three.module.min.js:three.module.min.js examples/jsm/controls/OrbitControls.js:OrbitControls.js LICENSE:LICENSE; do
  src="$tmp/package/${pair%%:*}" dst="$root/third_party/three/${pair##*:}"
  if [ "${1:-}" = --update ]; then cp "$src" "$dst"
  elif ! cmp -s "$src" "$dst"; then echo "third_party/three/${pair##*:} differs from three@$version"; status=1; fi
done
[ $status = 0 ] && echo "third_party/three matches three@$version"
exit $status
