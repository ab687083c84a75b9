#!/usr/bin/env bash
# End to end: the default recipe runs, its outputs are valid and closed, and the
# same seed gives byte-identical files for any thread count.
set -uo pipefail
bin=$1; tmp=$2
. "$(dirname "$0")/lib.sh"
rm -rf "$tmp"; mkdir -p "$tmp"

# the default recipe at its default size, as a user runs it
check "default run" bash -c "'$bin' run recipes/canyon.lua --out '$tmp/default' --preview > '$tmp/default.log' 2>&1"
for f in terrain.glb terrain.obj instances.ply scatter.json scatter_udk.t3d scatter_ue5.t3d level.usda tiles/tiles.json preview.png closeup_arch.png closeup_canyon.png vegetation.png map.png; do check "default writes $f" test -s "$tmp/default/$f"; done
check "no staging folder left" bash -c "! ls -a '$tmp/default' | grep -q staging"
# the stage cache (issue 15): a second run recomputes nothing and writes the
# same bytes (previews included); one vegetation parameter recomputes only
# the scatter and the export
check "warm run" bash -c "'$bin' run recipes/canyon.lua --out '$tmp/warm' --preview > '$tmp/warm.log' 2>&1"
check "warm run: every stage cached" test "$(grep -c 'stage .* cached' "$tmp/warm.log")" -eq 9
check "warm run: the cold run's bytes" diff -r -x .strata-outputs "$tmp/default" "$tmp/warm"
check "vegetation parameter run" bash -c "'$bin' run recipes/canyon.lua --out '$tmp/veg' -p vegetation.trees=0.02 > '$tmp/veg.log' 2>&1"
check "a vegetation parameter recomputes only scatter and export" \
  test "$(grep -E 'stage [a-z]+ +[0-9.]+ s' "$tmp/veg.log" | awk '{print $3}' | tr '\n' ' ')" = "scatter export "
# the level is one surface: the extrusion's walls and bottom are gone (open edges
# only along the level's border), no NaN
check "glb surface, no NaN" "$bin" run tests/recipes/check_mesh.lua --quiet --out "$tmp/chk" -p path="$tmp/default/terrain.glb" -p min_triangles=10000 -p closed=false
check "obj surface, no NaN" "$bin" run tests/recipes/check_mesh.lua --quiet --out "$tmp/chk" -p path="$tmp/default/terrain.obj" -p min_triangles=10000 -p closed=false
check "walls and bottom removed" "$bin" run tests/recipes/check_canyon.lua --quiet --out "$tmp/chk" -p path="$tmp/default/terrain.glb"
# the game mesh (issue 11): the budget, UVs, manifold, open edges only on the border
check "game mesh: budget, uv, manifold" "$bin" run tests/recipes/check_game.lua --quiet --out "$tmp/chk" -p path="$tmp/default/terrain.glb"
check "obj keeps the uv (vt)" grep -q "^vt " "$tmp/default/terrain.obj"
# colour and scatter (issue 12): every rule placed some, no tree on a wall, in
# the tunnel, on the arch or under anything; ivy on walls; colours and masks in the glTF
check "instances: trees on open flat ground, ivy on walls" "$bin" run tests/recipes/check_scatter.lua --quiet --out "$tmp/chk" -p instances="$tmp/default/instances.ply" -p terrain="$tmp/default/terrain.glb"
check "colour and scatter logged" grep -q "scatter trees" "$tmp/default.log"
# UV quality on every source (the recipe logs it): stretch p95 <= 2, no flipped triangles
for src in terrain tunnel arch; do
  check "uv quality: $src" awk -v s="$src" '$2 == "uv" && $3 == s { found = 1; p95 = $8; sub(",", "", p95); if (p95 + 0 > 2 || $9 + 0 != 0) bad = 1 }
    END { exit !(found && !bad) }' "$tmp/default.log"
done
check "game mesh: 1.5 x the triangles per m^2 near the track" awk '/triangles per m\^2 within 10 m/ { found = 1; if ($4 + 0 <= 1.5 * $14) bad = 1 } END { exit !(found && !bad) }' "$tmp/default.log"
# the layout's solids are closed, ready for the volume stage; the paths exist
for f in tunnel arch; do
  check "$f solid closed" "$bin" run tests/recipes/check_mesh.lua --quiet --out "$tmp/chk" -p path="$tmp/default/inputs/$f.obj" -p min_triangles=100
done
for f in path_1 path_2; do
  check "$f surface written" "$bin" run tests/recipes/check_mesh.lua --quiet --out "$tmp/chk" -p path="$tmp/default/inputs/$f.obj" -p closed=false
done
if [ -f tools/node_modules/gltf-validator/package.json ]; then
  check "glTF validator: zero errors" node tools/validate-gltf.mjs "$tmp/default/terrain.glb"
  for t in "$tmp"/default/tiles/*.glb; do check "glTF validator: $(basename "$t")" node tools/validate-gltf.mjs "$t"; done
else
  bad "gltf-validator is not installed (run scripts/install-deps.sh)"
fi

# determinism: same seed, 1 and 2 threads, twice
small=(-p size=80 -p cells=40 -p voxel=1 --preview --quiet)
"$bin" run recipes/canyon.lua --no-cache --out "$tmp/t1" -p seed=3 --threads 1 "${small[@]}"
"$bin" run recipes/canyon.lua --no-cache --out "$tmp/t2" -p seed=3 --threads 2 "${small[@]}"
"$bin" run recipes/canyon.lua --no-cache --out "$tmp/t2b" -p seed=3 --threads 2 "${small[@]}"
"$bin" run recipes/canyon.lua --no-cache --out "$tmp/s4" -p seed=4 --threads 2 "${small[@]}"
for f in terrain.glb terrain.obj instances.ply scatter.json scatter_ue5.t3d level.usda tiles/tiles.json preview.png; do
  check "$f identical for --threads 1 and 2" cmp -s "$tmp/t1/$f" "$tmp/t2/$f"
  check "$f identical run to run" cmp -s "$tmp/t2/$f" "$tmp/t2b/$f"
done
check "another seed gives another terrain" bash -c "! cmp -s '$tmp/t2/terrain.glb' '$tmp/s4/terrain.glb'"

# rock assets from primitives: three closed, displaced meshes
check "rocks recipe" "$bin" run recipes/rocks.lua --out "$tmp/rocks" -p levels=3 --quiet
for f in boulder slab ring; do
  check "rock $f closed" "$bin" run tests/recipes/check_mesh.lua --quiet --out "$tmp/chk" -p path="$tmp/rocks/$f.glb" -p min_triangles=1000 -p weld=true
done
if [ -f tools/node_modules/gltf-validator/package.json ]; then
  for f in boulder slab ring; do check "glTF validator: rock $f" node tools/validate-gltf.mjs "$tmp/rocks/$f.glb"; done
fi

# the report's export test (issue 13): beams along a swept curve, every format
check "beams recipe" "$bin" run recipes/beams.lua --out "$tmp/beams" --preview --quiet
for f in scatter.json beams_udk.t3d beams_ue5.t3d beams.glb beams.usda beams.ply tiles/tiles.json preview.png; do
  check "beams writes $f" test -s "$tmp/beams/$f"
done
check "beams: the UE5 T3D has a light actor" grep -q "Class=/Script/Engine.PointLight" "$tmp/beams/beams_ue5.t3d"
if [ -f tools/node_modules/gltf-validator/package.json ]; then
  check "glTF validator: beams.glb" node tools/validate-gltf.mjs "$tmp/beams/beams.glb"
fi

# Blender, where installed, imports the instanced glTF headless
if command -v blender > /dev/null 2>&1; then
  check "blender imports beams.glb" blender -b --python tests/recipes/blender_import.py -- "$tmp/beams/beams.glb" 2
else
  echo "skip: blender is not installed; the glTF import check did not run"
fi

# the second example recipe runs too
check "island recipe" "$bin" run recipes/island.lua --out "$tmp/island" -p cells=40 --quiet
check "island writes ply" test -s "$tmp/island/island.ply"
finish
