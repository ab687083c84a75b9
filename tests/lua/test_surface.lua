-- Surface clean-up from Lua: mesh:fuse and mesh:keep_sourced (new meshes +
-- reports), both source-table forms, sorted name order, option checks and
-- values-not-mutation.
local S = require "strata"
local T = dofile "tests/lua/testlib.lua"

-- a unit cube as a triangle soup: 12 triangles, 36 points, none shared
local corners = { {0,0,0}, {1,0,0}, {1,1,0}, {0,1,0}, {0,0,1}, {1,0,1}, {1,1,1}, {0,1,1} }
local quads = { {1,4,3,2}, {5,6,7,8}, {1,2,6,5}, {3,4,8,7}, {2,3,7,6}, {1,5,8,4} }
local points, faces = {}, {}
for _, q in ipairs(quads) do
  for _, tri in ipairs { {q[1], q[2], q[3]}, {q[1], q[3], q[4]} } do
    local f = {}
    for _, c in ipairs(tri) do
      points[#points + 1] = corners[c]
      f[#f + 1] = #points
    end
    faces[#faces + 1] = f
  end
end
local soup = S.mesh { points = points, faces = faces }
T.check(soup:point_count() == 36 and soup:face_count() == 12, "soup built")

local fused, rep = soup:fuse { distance = 0.1 }
T.check(getmetatable(fused).__name == "strata.Mesh", "fuse returns a mesh")
T.check(fused:point_count() == 8 and fused:face_count() == 12, "fused to 8 points")
T.check(rep.merged == 28 and rep.removed_faces == 0, "fuse report")
local e = fused:edges()
T.check(e.open == 0 and e.nonmanifold == 0, "fused cube is closed")
T.near(fused:signed_volume(), 1, 1e-6, "volume")
T.check(soup:point_count() == 36, "the input is unchanged")
local d, rd = soup:fuse()
T.check(d:point_count() == 8, "default distance")
T.near(rd.distance, 0.5, 1e-6, "default distance is half the median edge")
local same = soup:fuse { distance = 0.1 }
T.check(same:hash() == fused:hash(), "fuse is deterministic")
local far, rf = fused:fuse { distance = 0.9 }
T.check(far:point_count() == 8 and rf.merged == 0, "points farther than the distance stay")
local all, ra = fused:fuse { distance = 1.5 }
T.check(all:point_count() == 1 and all:face_count() == 0 and ra.removed_faces == 12, "degenerate faces removed")

T.raises(function() soup:fuse { distanse = 1 } end, "mesh:fuse: unknown option 'distanse' (did you mean 'distance'?) (known: distance)")
T.raises(function() soup:fuse { distance = -1 } end, "mesh:fuse: option 'distance' must be more than 0, got -1")
-- an explicit 0 is a value, not "the default": refused rather than silently fused at the default distance
T.raises(function() soup:fuse { distance = 0 } end, "mesh:fuse: option 'distance' must be more than 0, got 0")
T.raises(function() soup:fuse { distance = 1e-50 } end, "option 'distance' (1e-50 m) is too small for a float; leave it out for the default")
T.raises(function() soup:fuse { distance = "1" } end, "option 'distance' must be a number, got \"1\"")
T.raises(function() soup:fuse(0.1) end, "mesh:fuse: expected a table of options {distance}, got 0.1")
local nofaces = S.points { {0, 0, 0}, {1, 0, 0} }
T.raises(function() nofaces:fuse() end, "strata.Points has no method 'fuse'")

-- keep_sourced: an extruded terrain keeps only its top
local grid = S.grid { size = {10, 10}, cells = {10, 10} }
local solid = grid:extrude { depth = 10 }
local kept, r = solid:keep_sourced({ { "terrain", grid } }, { tolerance = 1 })
T.check(kept:face_count() == grid:face_count(), "only the top is kept")
T.check(r.kept == grid:face_count() and r.deleted == solid:face_count() - grid:face_count(), "report counts")
T.check(r.counts.terrain == grid:face_count() and r.order[1] == "terrain", "per-source counts")
local src, top, grp = kept:attr("source", "face"), kept:attr("group:top", "face"), kept:attr("group:terrain", "face")
local ok = true
for i = 1, kept:face_count() do ok = ok and src[i] == 1 and top[i] == 1 and grp[i] == 1 end
T.check(ok, "every kept face is a top face with source 1")
T.check(not solid:has("source", "face"), "the input is unchanged")

-- a tunnel ceiling above the ground: a second source, listed with a mesh list
local box = S.mesh { points = { {-2,2,-5}, {2,2,-5}, {2,2,5}, {-2,2,5} }, faces = { {1, 2, 3, 4} } } -- faces down
local both = S.mesh {
  points = { {-2,2,-5}, {2,2,-5}, {2,2,5}, {-2,2,5}, {-2,-9,-5}, {2,-9,-5}, {2,-9,5} },
  faces = { {1, 2, 3, 4}, {5, 6, 7} },
}
local k2, r2 = both:keep_sourced({ { "terrain", { grid } }, { name = "tunnel", box } }, { tolerance = 0.5 })
T.check(k2:face_count() == 1 and r2.counts.tunnel == 1 and r2.counts.terrain == 0 and r2.deleted == 1,
  "the downward-facing ceiling is kept, the far face deleted")
T.check(k2:attr("source", "face")[1] == 2 and k2:attr("group:tunnel", "face")[1] == 1, "ceiling tagged tunnel")

-- the name -> mesh form is processed in sorted name order (never table order)
local k3, r3 = both:keep_sourced({ tunnel = box, terrain = grid }, { tolerance = 0.5 })
T.check(r3.order[1] == "terrain" and r3.order[2] == "tunnel", "sorted names")
T.check(k3:hash() == k2:hash(), "map form equals the ordered list in sorted order")
local _, rdef = solid:keep_sourced { terrain = grid }
T.check(rdef.tolerance > 0, "default tolerance")

T.raises(function() solid:keep_sourced({ terrain = grid }, { tolerence = 1 }) end,
  "mesh:keep_sourced: unknown option 'tolerence' (did you mean 'tolerance'?) (known: tolerance)")
T.raises(function() solid:keep_sourced { terrain = grid, tolerance = 1 } end,
  "mesh:keep_sourced: source 'tolerance' must be a strata.Mesh or a list of them, got 1 (options go in a second table")
T.raises(function() solid:keep_sourced { { "terrain", 3 } } end, "mesh:keep_sourced: source 'terrain' must be a strata.Mesh or a list of them, got 3")
T.raises(function() solid:keep_sourced { { "terrain", { grid, 3 } } } end, "source 'terrain': item 2 must be a strata.Mesh, got 3")
T.raises(function() solid:keep_sourced { terrain = {} } end, "source 'terrain' has an empty mesh list")
T.raises(function() solid:keep_sourced { { "a", grid }, { "a", grid } } end, "mesh:keep_sourced: source name 'a' is given twice")
T.raises(function() solid:keep_sourced {} end, "mesh:keep_sourced: no sources given")
T.raises(function() solid:keep_sourced { { "a", grid }, b = grid } end, "the source list mixes list entries with other keys")
T.raises(function() solid:keep_sourced { { 1, grid } } end, "source 1 needs a name string first")
T.raises(function() solid:keep_sourced { grid } end, "source 1 must be a table {name, mesh_or_list}, got a strata.Mesh")
T.raises(function() solid:keep_sourced { [true] = grid } end, "source names must be strings")
T.raises(function() solid:keep_sourced(grid) end, "mesh:keep_sourced: argument 1 (sources) must be a table")
T.raises(function() solid:keep_sourced({ terrain = grid }, { tolerance = -1 }) end, "mesh:keep_sourced: option 'tolerance' must be more than 0, got -1")
-- an explicit 0 is a value: refused, never read as the default
T.raises(function() solid:keep_sourced({ terrain = grid }, { tolerance = 0 }) end, "mesh:keep_sourced: option 'tolerance' must be more than 0, got 0")
local released = S.grid { size = {10, 10}, cells = {2, 2} }
do local _ <close> = released end
T.raises(function() solid:keep_sourced { terrain = released } end, "source 'terrain' has a released mesh")

-- a parameter view (S.params: a read-only proxy with __index, __pairs, __len)
-- works as the source list, in both forms, and inside an entry
local P = S.params { list = { { "terrain", { grid } }, { name = "tunnel", box } }, map = { tunnel = box, terrain = grid } }
local kv, rv = both:keep_sourced(P.list, { tolerance = 0.5 })
T.check(kv:hash() == k2:hash() and rv.order[2] == "tunnel" and rv.counts.tunnel == 1, "a parameter view as the ordered list")
local km, rm = both:keep_sourced(P.map, { tolerance = 0.5 })
T.check(km:hash() == k3:hash() and rm.order[1] == "terrain", "a parameter view as the name map")

T.done()
