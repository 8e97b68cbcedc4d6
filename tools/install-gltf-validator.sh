#!/usr/bin/env bash
# Installs the Khronos glTF Validator (npm package gltf-validator, run by tools/gltf-validate.mjs)
# into a cache folder: ${GIM_NPM_CACHE:-$HOME/.cache/gim-npm}. Idempotent: does nothing when the
# pinned version is already there. Prints the folder. Needs Node.js and npm (tools/install-deps.sh).
set -euo pipefail
version="${GIM_GLTF_VALIDATOR_VERSION:-2.0.0-dev.3.10}"
dir="${GIM_NPM_CACHE:-$HOME/.cache/gim-npm}"
package="$dir/node_modules/gltf-validator/package.json"
installed() {
  [ -f "$package" ] && node -e 'process.exit(require(process.argv[1]).version === process.argv[2] ? 0 : 1)' "$package" "$version"
}
if ! command -v npm >/dev/null 2>&1 || ! command -v node >/dev/null 2>&1; then
  echo "install-gltf-validator: node and npm are required (bash tools/install-deps.sh)" >&2
  exit 1
fi
if installed; then
  echo "install-gltf-validator: gltf-validator $version already in $dir"
  exit 0
fi
mkdir -p "$dir"
npm install --prefix "$dir" --no-audit --no-fund --loglevel=error "gltf-validator@$version" >&2
installed || { echo "install-gltf-validator: npm did not install gltf-validator $version into $dir" >&2; exit 1; }
echo "install-gltf-validator: gltf-validator $version in $dir"
