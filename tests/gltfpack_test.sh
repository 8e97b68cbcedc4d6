#!/usr/bin/env bash
# EXT_meshopt_compression as gltfpack writes it (-c, -cc): the bundled scenes packed with and
# without compression read as the same mesh (gim info) and the same surface (gim eval). Skipped
# (exit 77) when Node.js or gltfpack (tools/install-gltfpack.sh) is not installed.
#   tests/gltfpack_test.sh GIM SOURCE_DIR
set -u
gim=$1
src=$2
cli="${GIM_NPM_CACHE:-$HOME/.cache/gim-npm}/node_modules/gltfpack/cli.js"
if ! command -v node >/dev/null 2>&1 || [ ! -f "$cli" ]; then
  echo "gltfpack not installed (bash tools/install-gltfpack.sh): skipped"
  exit 77
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failed=0
# flags, then the least PSNR (dB of the bounding-box diagonal) of the packed surface against the
# uncompressed one: lossless codecs alone (-noq -c) leave it identical; -cc quantizes positions.
for scene in square_torus open_box; do
  node "$cli" -i "$src/scenes/$scene.obj" -o "$tmp/plain.glb" -noq >/dev/null 2>&1 ||
    { echo "FAILED: gltfpack -noq on $scene.obj"; failed=1; continue; }
  for case in "-noq -c:300" "-cc:80"; do
    flags=${case%:*}
    least=${case#*:}
    node "$cli" -i "$src/scenes/$scene.obj" -o "$tmp/packed.glb" $flags >/dev/null 2>&1 ||
      { echo "FAILED: gltfpack $flags on $scene.obj"; failed=1; continue; }
    grep -q EXT_meshopt_compression "$tmp/packed.glb" || { echo "FAILED: gltfpack $flags wrote no EXT_meshopt_compression"; failed=1; }
    plain=$("$gim" info "$tmp/plain.glb" 2>&1 | sed -n 3p | sed 's/^[^:]*: //')
    packed=$("$gim" info "$tmp/packed.glb" 2>&1 | sed -n 3p | sed 's/^[^:]*: //')
    psnr=$("$gim" eval "$tmp/plain.glb" "$tmp/packed.glb" 2>&1 | sed -n 's/.*psnr \([0-9.]*\) dB.*/\1/p' | head -1)
    if [ -n "$plain" ] && [ "$plain" = "$packed" ] && [ -n "$psnr" ] && awk -v p="$psnr" -v l="$least" 'BEGIN { exit !(p >= l) }'; then
      echo "ok: $scene.obj gltfpack $flags: $packed, PSNR $psnr dB (>= $least)"
    else
      echo "FAILED: $scene.obj gltfpack $flags: '$packed' (uncompressed '$plain'), PSNR '$psnr' (>= $least)"
      failed=1
    fi
  done
done
exit $failed
