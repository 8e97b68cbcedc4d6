#!/usr/bin/env bash
# End-to-end checks of the gim program: the main job, error handling, no partial output,
# determinism, --help everywhere. Usage: cli_test.sh path/to/gim source-dir
set -u
gim="$1"
src="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
passed=0
failed=0
ok() { passed=$((passed + 1)); }
bad() { failed=$((failed + 1)); echo "FAIL: $*"; }

# expect_error CMD...: non-zero exit, exactly one line on stderr (stdout may hold progress).
expect_error() {
  "$@" >"$tmp/out" 2>"$tmp/err"
  local rc=$?
  local lines
  lines=$(wc -l <"$tmp/err")
  if [ $rc -ne 0 ] && [ "$lines" -eq 1 ]; then ok; else
    bad "expected one-line error from: $* (rc=$rc, stderr lines=$lines)"; cat "$tmp/err"; fi
}

# The main job on the bundled default scene.
"$gim" bake "$src/scenes/open_box.obj" -o "$tmp/box.gim.exr" --resolution 33 >"$tmp/log" 2>&1 && ok || { bad "bake"; cat "$tmp/log"; }
grep -q "4 corners" "$tmp/log" && ok || bad "bake report names the 4 corners"
"$gim" remesh "$tmp/box.gim.exr" -o "$tmp/box.obj" >/dev/null && ok || bad "remesh to obj"
# A regular 950-gon stored as one face: its first (Floater) map folds 220 triangles by round-off
# (mean-value weights beside near-180-degree angles), so its stretch is infinite; the bake keeps
# that map rather than dividing the weights by the stretch (which left a column of the system
# without coefficients: "STRUCTURALLY SINGULAR"). Folds of such maps: issue 9.
awk 'BEGIN { n = 950; pi = atan2(0, -1); for (i = 0; i < n; i++) printf "v %.17g %.17g 0\n", cos(2 * pi * i / n), sin(2 * pi * i / n);
             printf "f"; for (i = 1; i <= n; i++) printf " %d", i; printf "\n" }' >"$tmp/gon950.obj"
"$gim" bake "$tmp/gon950.obj" -o "$tmp/gon950.gim.exr" --resolution 65 >"$tmp/log" 2>&1 && ok || { bad "bake of a one-face 950-gon"; cat "$tmp/log"; }
"$gim" remesh "$tmp/box.gim.exr" -o "$tmp/box.glb" >/dev/null && ok || bad "remesh to glb"
"$gim" info "$tmp/box.gim.exr" --json | grep -q '"resolution": 33' && ok || bad "info --json on a geometry image"
"$gim" info "$src/scenes/open_box.obj" | grep -q "a disk" && ok || bad "info on a mesh"
"$gim" eval "$src/scenes/open_box.obj" "$tmp/box.obj" --json --samples 5000 >"$tmp/eval.json" && ok || bad "eval"
python3 - "$tmp/eval.json" <<'PY' && ok || bad "eval json: recall and open edges"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["sharpRecall"] >= 0.9, r
assert r["openEdges"] > 0, r  # an open box keeps its border
PY

# The README's default scene: the paper's square torus, watertight after the round trip.
"$gim" bake "$src/scenes/square_torus.obj" -o "$tmp/torus.gim.exr" --resolution 33 --quiet && "$gim" remesh "$tmp/torus.gim.exr" -o "$tmp/torus.obj" >/dev/null && ok || bad "bake + remesh the square torus"
"$gim" eval "$src/scenes/square_torus.obj" "$tmp/torus.obj" --json --samples 5000 | grep -q '"openEdges": 0,' && ok || bad "the square torus reconstructs watertight"

# Multi-chart (issue 9): the square torus's faces, annuli split into disks: watertight, every sharp edge kept.
# --charts auto is the default; --resolution (an N x N image) asks for one chart.
"$gim" bake "$src/scenes/square_torus.obj" -o "$tmp/torus_mc.gim.exr" --budget 4225 >"$tmp/log" 2>&1 && "$gim" info "$tmp/torus_mc.gim.exr" --json | python3 -c 'import json,sys; d=json.load(sys.stdin); assert d["charts"] > 7, d["charts"]' && ok || { bad "bake is --charts auto by default"; cat "$tmp/log"; }
"$gim" info "$tmp/torus.gim.exr" --json | python3 -c 'import json,sys; d=json.load(sys.stdin); assert d["charts"] == 1, d["charts"]' && ok || bad "bake --resolution keeps one chart"
"$gim" bake "$src/scenes/square_torus.obj" -o "$tmp/torus_lv.gim.exr" --budget 4096 --levels 2 --quiet && "$gim" info "$tmp/torus_lv.gim.exr" --json | python3 -c 'import json,sys; d=json.load(sys.stdin); assert d["charts"] == 1, d["charts"]' && ok || bad "bake --levels keeps one chart"
"$gim" bake "$src/scenes/square_torus.obj" -o "$tmp/torus_1.gim.exr" --budget 4225 --charts 1 --quiet && "$gim" info "$tmp/torus_1.gim.exr" --json | python3 -c 'import json,sys; d=json.load(sys.stdin); assert d["charts"] == 1, d["charts"]' && ok || bad "bake --charts 1"
"$gim" eval "$src/scenes/square_torus.obj" "$tmp/torus_mc.gim.exr" --json --samples 5000 | python3 -c 'import json,sys; d=json.loads(sys.stdin.read().strip().splitlines()[-1]); assert d["openEdges"] == 0 and d["nonManifoldEdges"] == 0 and d["sharpRecall"] > 0.999, d' && ok || bad "--charts auto reconstructs watertight"
"$gim" bake "$src/scenes/square_torus.obj" -o "$tmp/x.gim.exr" --charts 3 >/dev/null 2>&1 && bad "--charts 3 accepted" || ok
# Measured spacings: the default bakes the charts again at spacings from their errors and says so;
# --no-refine bakes once.
"$gim" bake "$src/scenes/square_torus.obj" -o "$tmp/torus_m.gim.exr" --budget 1089 >"$tmp/log" 2>&1 && grep -q "measured spacings kept" "$tmp/log" && ok || { bad "bake reports its measured spacings"; cat "$tmp/log"; }
"$gim" bake "$src/scenes/square_torus.obj" -o "$tmp/torus_n.gim.exr" --budget 1089 --no-refine >"$tmp/log" 2>&1 && ! grep -q "measured spacings" "$tmp/log" && ! cmp -s "$tmp/torus_m.gim.exr" "$tmp/torus_n.gim.exr" && ok || bad "bake --no-refine bakes once"
expect_error "$gim" bake "$src/scenes/square_torus.obj" -o "$tmp/x.gim.exr" --no-refine --charts 1
# --rectangles (experimental): W x H charts, reported by info, watertight, rendered and remeshed.
"$gim" bake "$src/scenes/square_torus.obj" -o "$tmp/torus_r.gim.exr" --budget 4225 --rectangles --quiet && "$gim" info "$tmp/torus_r.gim.exr" --json | python3 -c 'import json,sys; d=json.load(sys.stdin); r=[c for c in d["chartList"] if c["width"] != c["height"]]; assert r and all("resolution" not in c for c in r), d["chartList"]' && ok || bad "bake --rectangles makes W x H charts"
"$gim" eval "$src/scenes/square_torus.obj" "$tmp/torus_r.gim.exr" --json --samples 5000 | python3 -c 'import json,sys; d=json.loads(sys.stdin.read().strip().splitlines()[-1]); assert d["openEdges"] == 0 and d["nonManifoldEdges"] == 0 and d["sharpRecall"] > 0.999, d' && ok || bad "--rectangles reconstructs watertight"
"$gim" remesh "$tmp/torus_r.gim.exr" -o "$tmp/torus_r.glb" >/dev/null && ok || bad "remesh of rectangular charts"
expect_error "$gim" bake "$src/scenes/square_torus.obj" -o "$tmp/x.gim.exr" --rectangles --resolution 33

# Determinism: same input and options, same bytes.
"$gim" bake "$src/scenes/open_box.obj" -o "$tmp/box2.gim.exr" --resolution 33 --quiet && cmp -s "$tmp/box.gim.exr" "$tmp/box2.gim.exr" && ok || bad "bake is not byte-identical"
"$gim" bake "$src/scenes/open_box.obj" -o "$tmp/plain.gim.exr" --resolution 33 --no-snap --quiet && ok || bad "bake --no-snap"
"$gim" info "$tmp/plain.gim.exr" --json | grep -q '"snapped": false' && ok || bad "no-snap is recorded"

# Generated scenes.
for s in figure4 open-box flat-grid square-torus pipe-hole holed-slab perforated-plate; do
  "$gim" scene $s -o "$tmp/$s.obj" >/dev/null && ok || bad "scene $s"
done

# Errors: one line, non-zero, no partial output.
expect_error "$gim" bake "$tmp/missing.obj" -o "$tmp/x.gim.exr"
[ ! -e "$tmp/x.gim.exr" ] && ok || bad "failed bake left a file"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n' >"$tmp/range.obj"
expect_error "$gim" bake "$tmp/range.obj" -o "$tmp/x.gim.exr"
grep -q "range.obj" "$tmp/err" && ok || bad "error names the file"
# Two components: two charts of one mesh. A bowtie (two triangles sharing one vertex) is repaired
# into two components as well.
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 0 0\nv 6 0 0\nv 5 1 0\nf 1 2 3\nf 4 5 6\n' >"$tmp/two.obj"
"$gim" bake "$tmp/two.obj" -o "$tmp/two.gim.exr" --budget 512 --quiet && ok || bad "two components bake"
"$gim" info "$tmp/two.gim.exr" --json | grep -q '"charts": 2' && ok || bad "two components are two charts"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv -1 0 0\nv 0 -1 0\nf 1 2 3\nf 1 4 5\n' >"$tmp/bowtie.obj"
"$gim" info "$tmp/bowtie.obj" --json | grep -q '"nonManifoldVertices": 1' && ok || bad "info counts the repair of a bowtie"
"$gim" bake "$tmp/bowtie.obj" -o "$tmp/bowtie.gim.exr" --budget 512 >"$tmp/log" 2>&1 && grep -q "1 vertices split" "$tmp/log" && ok || { bad "a bowtie bakes, repaired"; cat "$tmp/log"; }
expect_error "$gim" bake "$src/scenes/open_box.obj" -o "$tmp/x.exr"  # the format's name is .gim.exr
# A glTF scene through the whole chain: bake, info, remesh to glTF (validated when the Khronos
# validator is installed), eval in world space.
"$gim" scene square-torus -o "$tmp/torus.glb" >/dev/null && "$gim" bake "$tmp/torus.glb" -o "$tmp/torus_glb.gim.exr" --budget 4096 --quiet && ok || bad "bake a glb"
"$gim" remesh "$tmp/torus_glb.gim.exr" -o "$tmp/torus_r.glb" >/dev/null && ok || bad "remesh a scene to glb"
if node "$src/tools/gltf-validate.mjs" "$tmp/torus_r.glb" >"$tmp/val" 2>&1; then ok; else
  rc=$?; if [ $rc -eq 77 ]; then echo "skipped: glTF validator not installed"; else bad "validator: $(cat "$tmp/val")"; fi; fi
"$gim" eval "$tmp/torus.glb" "$tmp/torus_r.glb" --json --samples 5000 | grep -q '"openEdges": 0,' && ok || bad "the glb round trip is watertight"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n' >"$tmp/tet.obj"
"$gim" bake "$tmp/tet.obj" -o "$tmp/tet.gim.exr" --resolution 17 --quiet && "$gim" remesh "$tmp/tet.gim.exr" -o "$tmp/tet_r.obj" >/dev/null && ok || bad "a closed tetrahedron bakes (cut to a disk)"
"$gim" eval "$tmp/tet.obj" "$tmp/tet_r.obj" --json --samples 2000 | grep -q '"openEdges": 0,' && ok || bad "the closed tetrahedron reconstructs watertight"
expect_error "$gim" bake "$src/scenes/open_box.obj" -o "$tmp/x.gim.exr" --resolution 2
expect_error "$gim" bake "$src/scenes/open_box.obj" -o "$tmp/x.gim.exr" --resolution 1000000
expect_error "$gim" bake "$src/scenes/open_box.obj" -o "$tmp/x.gim.exr" --resolution abc
expect_error "$gim" bake "$src/scenes/open_box.obj" -o "$tmp/x.gim.exr" --frobnicate
expect_error "$gim" bake "$src/scenes/open_box.obj" -o "$tmp/nodir/x.gim.exr"
[ ! -e "$tmp/x.gim.exr" ] && ok || bad "failed bakes left a file"
ls "$tmp" | grep -q "tmp-" && bad "temporary file left behind" || ok
printf 'not an exr' >"$tmp/fake.gim.exr"
expect_error "$gim" remesh "$tmp/fake.gim.exr" -o "$tmp/y.obj"
[ ! -e "$tmp/y.obj" ] && ok || bad "failed remesh left a file"
expect_error "$gim" info "$tmp/fake.gim.exr"
expect_error "$gim" frobnicate
expect_error "$gim" scene teapot -o "$tmp/t.obj"
expect_error "$gim" scene open-box -o "$tmp/t.obj" --subdivision 0
grep -q "between 1 and 1024" "$tmp/err" && ok || bad "the subdivision range message"

# Level of detail: a chain per chart, listed by info, deterministic; refused where N has no halves.
"$gim" scene square-torus -o "$tmp/torus_lod.obj" >/dev/null
"$gim" bake "$tmp/torus_lod.obj" -o "$tmp/torus_lod.gim.exr" --resolution 65 --lod >"$tmp/log" 2>&1 && ok || { bad "bake --lod"; cat "$tmp/log"; }
grep -q "lod level 3 9x9" "$tmp/log" && grep -q "lod: 1 of 1 charts with a chain, 4 levels, 8 x 8 tiles" "$tmp/log" && ok || { bad "bake --lod reports its levels"; cat "$tmp/log"; }
"$gim" bake "$tmp/torus_lod.obj" -o "$tmp/torus_lod2.gim.exr" --resolution 65 --lod --quiet && cmp -s "$tmp/torus_lod.gim.exr" "$tmp/torus_lod2.gim.exr" && ok || bad "bake --lod is deterministic"
"$gim" bake "$tmp/torus_lod.obj" -o "$tmp/torus_l2.gim.exr" --resolution 65 --levels 2 --quiet && "$gim" info "$tmp/torus_l2.gim.exr" --json | python3 -c 'import json,sys; d=json.load(sys.stdin); l=d["chartList"][0]["lod"]; assert [x["n"] for x in l] == [65, 33], l' && ok || bad "bake --levels 2 stores two levels"
"$gim" info "$tmp/torus_lod.gim.exr" | grep -q "4 levels, 8x8 tiles" && ok || { bad "info lists the levels"; "$gim" info "$tmp/torus_lod.gim.exr"; }
"$gim" bake "$tmp/torus_lod.obj" -o "$tmp/torus_c.gim.exr" --resolution 65 --lod --compact --quiet && [ "$(stat -c %s "$tmp/torus_c.gim.exr")" -lt "$(stat -c %s "$tmp/torus_lod.gim.exr")" ] && "$gim" info "$tmp/torus_c.gim.exr" --json | grep -q '"version": 3' && ok || bad "bake --compact writes a smaller version-3 file"
expect_error "$gim" bake "$tmp/torus_lod.obj" -o "$tmp/r.gim.exr" --resolution 100 --lod
expect_error "$gim" bake "$tmp/torus_lod.obj" -o "$tmp/r.gim.exr" --levels 1
[ ! -e "$tmp/r.gim.exr" ] && ok || bad "a refused bake left a file"

# Rendering (when built with Vulkan): the main job's last step, and its errors.
commands="bake remesh info eval scene"
if "$gim" --help | grep -q "render IN"; then
  commands="$commands render"
  "$gim" render "$tmp/box.gim.exr" -o "$tmp/box.png" --width 128 --height 128 --validate >"$tmp/log" 2>&1 && [ -s "$tmp/box.png" ] && ok || { bad "render a geometry image"; cat "$tmp/log"; }
  "$gim" render "$tmp/box.obj" -o "$tmp/mesh.png" --width 128 --height 128 --shading normals --wireframe >/dev/null 2>&1 && [ -s "$tmp/mesh.png" ] && ok || bad "render a mesh"
  "$gim" render "$tmp/torus_r.gim.exr" -o "$tmp/torus_r.png" --width 128 --height 128 --validate >"$tmp/log" 2>&1 && [ -s "$tmp/torus_r.png" ] && ok || { bad "render rectangular charts"; cat "$tmp/log"; }
  expect_error "$gim" render "$tmp/box.gim.exr" -o "$tmp/r.png" --shading glossy
  expect_error "$gim" render "$tmp/fake.gim.exr" -o "$tmp/r.png"
  VK_ICD_FILENAMES=/nonexistent.json VK_DRIVER_FILES=/nonexistent.json expect_error "$gim" render "$tmp/box.gim.exr" -o "$tmp/r.png"
  expect_error "$gim" render "$tmp/box.gim.exr" -o "$tmp/r.png" --azimuth nan
  expect_error "$gim" render "$tmp/box.gim.exr" -o "$tmp/r.png" --up w
  expect_error "$gim" render "$tmp/box.gim.exr" -o "$tmp/nodir/r.png"
  [ ! -e "$tmp/r.png" ] && ok || bad "failed render left a file"
  # LOD: fewer triangles than the full image, the JSON statistics as the last line.
  "$gim" render "$tmp/torus_lod.gim.exr" -o "$tmp/full.png" --width 128 --height 128 --stats --frames 1 >"$tmp/full.log" 2>&1 && ok || { bad "render --stats"; cat "$tmp/full.log"; }
  "$gim" render "$tmp/torus_lod.gim.exr" -o "$tmp/lod.png" --width 128 --height 128 --lod --stats --frames 1 --validate >"$tmp/lod.log" 2>&1 && ok || { bad "render --lod"; cat "$tmp/lod.log"; }
  python3 - "$tmp/full.log" "$tmp/lod.log" <<'PY' && ok || bad "render --lod --stats: fewer triangles, levels listed"
import json, sys
full = json.loads(open(sys.argv[1]).read().strip().splitlines()[-1])
lod = json.loads(open(sys.argv[2]).read().strip().splitlines()[-1])
assert 7000 < full["triangles"] <= 2 * 64 * 64, full
assert 0 < lod["triangles"] < full["triangles"], (lod, full)
assert len(lod["levels"]) == 4 and sum(lod["levels"]) == 64, lod
assert lod["ms"] > 0
PY
  expect_error "$gim" render "$tmp/box.gim.exr" -o "$tmp/r.png" --lod
  [ ! -e "$tmp/r.png" ] && ok || bad "a refused --lod render left a file"
fi

# --help on every subcommand.
for c in $commands; do
  "$gim" $c --help | grep -q "gim $c" && ok || bad "$c --help"
done

echo "$passed passed, $failed failed"
[ $failed -eq 0 ]
