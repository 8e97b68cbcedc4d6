#!/usr/bin/env bash
# Installs gltfpack (npm package gltfpack: meshoptimizer's glTF optimizer as WebAssembly, run by
# node) into the cache folder the glTF validator uses: ${GIM_NPM_CACHE:-$HOME/.cache/gim-npm}.
# gim_bench --scenes runs it as the peer of the scene table (gltfpack -si R). Idempotent: does
# nothing when the pinned version is already there. Prints the folder. Needs Node.js and npm
# (tools/install-deps.sh).
set -euo pipefail
version="${GIM_GLTFPACK_VERSION:-1.3.0}"
dir="${GIM_NPM_CACHE:-$HOME/.cache/gim-npm}"
package="$dir/node_modules/gltfpack/package.json"
installed() {
  [ -f "$package" ] && node -e 'process.exit(require(process.argv[1]).version === process.argv[2] ? 0 : 1)' "$package" "$version"
}
if ! command -v npm >/dev/null 2>&1 || ! command -v node >/dev/null 2>&1; then
  echo "install-gltfpack: node and npm are required (bash tools/install-deps.sh)" >&2
  exit 1
fi
if installed; then
  echo "install-gltfpack: gltfpack $version already in $dir"
  exit 0
fi
mkdir -p "$dir"
npm install --prefix "$dir" --no-audit --no-fund --loglevel=error "gltfpack@$version" >&2
installed || { echo "install-gltfpack: npm did not install gltfpack $version into $dir" >&2; exit 1; }
echo "install-gltfpack: gltfpack $version in $dir"
