-- UVs per source (issue 11): a flat terrain takes its source's UVs exactly;
-- "top" is world (x, -z) times the scale; a tube's wrap seam is split (no
-- triangle spans it); two sources meet at a seam of split corners; the
-- conformal relaxation removes a projection's stretch on a steep hill
-- without flips; transfer_uvs carries the dense UVs to a reduced mesh;
-- everything is the same for 1 and 2 threads.
local S = require "strata"
local T = dofile "tests/lua/testlib.lua"

local function corner_uv(m) return m:attr("uv"):totable() end

-- a flat terrain source with its own uv (the grid's 0..1), and a denser mesh on it
local src = S.grid { size = { 20, 20 }, cells = { 10, 10 } }
local dense = S.grid { size = { 20, 20 }, cells = { 40, 40 } }
local m = dense:project_uvs({ { "ground", src, mode = "source" } })
local uv, P = corner_uv(m), m:attr("P"):totable()
-- compare against the grid's own corner values at the same positions: the
-- grid's uv is linear in x and z, so interpolation gives it back exactly
local ref = dense:attr("uv"):totable()
local same = 0
for f = 1, m:face_count() do
  local c = m:face(f)
  for k = 1, 3 do
    local ci, i = 3 * (f - 1) + k, c[k]
    if math.abs(uv[2 * ci - 1] - ref[2 * i - 1]) < 1e-6 and math.abs(uv[2 * ci] - ref[2 * i]) < 1e-6 then same = same + 1 end
  end
end
T.check(same == 3 * m:face_count(), ("flat source: every corner takes the source's uv (%d of %d)"):format(same, 3 * m:face_count()))

-- "top": world (x, -z) in metres times the scale
local top = dense:project_uvs({ { "ground", src, mode = "top", scale = 0.5 } })
local tu, ok = corner_uv(top), 0
for f = 1, top:face_count() do
  local c = top:face(f)
  for k = 1, 3 do
    local ci, i = 3 * (f - 1) + k, c[k]
    if math.abs(tu[2 * ci - 1] - 0.5 * P[3 * i - 2]) < 1e-5 and math.abs(tu[2 * ci] + 0.5 * P[3 * i]) < 1e-5 then ok = ok + 1 end
  end
end
T.check(ok == 3 * top:face_count(), "top: uv = (x, -z) * scale")
local _, q = top:uv_quality()
T.check(q.stretch_p95 < 1.0001 and q.flipped == 0, ("flat top projection: no stretch (p95 %.4f), no flips"):format(q.stretch_p95))

-- a swept tube (closed circle profile): the shell's uv carried to a second,
-- finer tube on the same axis (its points off the shell's flat facets)
local axis = S.curve { { 0, 0, 0 }, { 0, 0, 30 } }:resample { spacing = 1 }
local shell = axis:sweep(S.profile.circle { radius = 3, segments = 12 })
local tube = axis:resample { spacing = 0.5 }:sweep(S.profile.circle { radius = 3.05, segments = 37 })
local tm, rep = tube:project_uvs({ { "tube", shell, mode = "shell" } })
T.check(rep.wrapped > 0 and rep.seam_points > 0, ("the wrap is unwrapped (%d faces) and split (%d seam points)"):format(rep.wrapped, rep.seam_points))
local period = tm:attr("uv_source:tube", "detail"):totable()[1]
T.check(math.abs(period - 2 * math.pi * 3 * 12 / (2 * math.pi) * 2 * math.sin(math.pi / 12)) < 0.05,
  ("the u period is the profile's length in metres (%.3f)"):format(period))
local tuv, spans = corner_uv(tm), 0
for f = 1, tm:face_count() do
  local lo_u, hi_u = math.huge, -math.huge
  for k = 1, 3 do
    local u = tuv[2 * (3 * (f - 1) + k) - 1]
    lo_u, hi_u = math.min(lo_u, u), math.max(hi_u, u)
  end
  if hi_u - lo_u > 0.5 * period then spans = spans + 1 end
end
T.check(spans == 0, ("no triangle of the tube spans its seam (%d do)"):format(spans))
local _, tq = tm:uv_quality()
T.check(tq.flipped == 0 and tq.stretch_p95 < 1.2, ("tube uv: p95 stretch %.3f, %d flipped"):format(tq.stretch_p95, tq.flipped))

-- two sources: a seam of split corners where they meet, and every face in one
local ground = S.grid { size = { 30, 30 }, cells = { 30, 30 } }
local g2 = S.grid { size = { 30, 30 }, cells = { 30, 30 } }
local west, east = {}, {}
local GP = g2:attr("P"):totable()
for f = 1, g2:face_count() do
  local c = g2:face(f)
  local cx = (GP[3 * c[1] - 2] + GP[3 * c[2] - 2] + GP[3 * c[3] - 2]) / 3
  west[f], east[f] = cx < 0 and 1 or 0, cx < 0 and 0 or 1
end
g2 = g2:set("group:west", S.array(west), "face"):set("group:east", S.array(east), "face")
local two, r2 = g2:project_uvs({ { "west", ground, mode = "top" }, { "east", ground, mode = "source" } })
T.check(r2.faces.west + r2.faces.east == g2:face_count() and r2.unassigned == 0, "every face belongs to one source")
T.check(r2.seam_points == 31, ("the seam between the sources splits its 31 points (%d)"):format(r2.seam_points))

-- a steep hill seen from above stretches; the conformal relaxation fixes it
local hill = S.grid { size = { 40, 40 }, cells = { 60, 60 } }
local HP = hill:attr("P"):map(function(_, x, y, z) return x, 14 * math.exp(-(x * x + z * z) / 60), z end)
hill = hill:set("P", HP):normals()
local proj = hill:project_uvs({ { "hill", hill, mode = "top" } })
local _, before = proj:uv_quality()
local relaxed, rr = proj:smooth_uvs { conformal = true, iterations = 0 }
local _, after = relaxed:uv_quality()
T.check(before.stretch_p95 > 1.5, ("the top projection stretches the hill (p95 %.2f)"):format(before.stretch_p95))
T.check(after.stretch_p95 < 1.1 and after.flipped == 0,
  ("conformal: p95 %.3f, %d flipped, %d steps"):format(after.stretch_p95, after.flipped, rr.cg_iterations))
local jac = proj:smooth_uvs { iterations = 30 }
local _, jq = jac:uv_quality()
T.check(jq.stretch_p95 < before.stretch_p95 and jq.flipped == 0, ("smoothing lowers stretch (p95 %.2f)"):format(jq.stretch_p95))

-- transfer: a reduced copy takes the dense uv (exactly, at the dense points it keeps)
local lo = relaxed:reduce { ratio = 0.1, measure = false }
local moved = lo:transfer_uvs(relaxed)
local _, lq = moved:uv_quality()
T.check(lq.flipped == 0, ("reduced hill: %d flipped uv triangles"):format(lq.flipped))
local bare, rt = lo:remove("uv"):transfer_uvs(relaxed)
local a, b = corner_uv(bare), corner_uv(moved)
local eq = 0
for i = 1, #a do if a[i] == b[i] then eq = eq + 1 end end
T.check(eq == #a and rt.far == 0, ("without its own uv the reduced mesh reads the same uv from the dense one (%d of %d)"):format(eq, #a))

-- the report's two passes: an unweighted prepass to half, then the weighted
-- pass to the target; an Array weight rides along, and the report counts
-- from the input
local n0 = relaxed:face_count()
local w = relaxed:attr("P"):component(1):map(function(_, x) return x < 0 and 10 or 1 end)
local two_pass, tr = relaxed:reduce { ratio = 0.1, prepass = 0.5, weight = w }
T.check(math.abs(two_pass:face_count() - 0.1 * n0) <= 0.01 * 0.1 * n0,
  ("prepass: %d faces for a target of %d"):format(two_pass:face_count(), math.floor(0.1 * n0)))
T.check(tr.faces_before == n0 and tr.hausdorff ~= nil and tr.hausdorff > 0 and not two_pass:has "__reduce_weight",
  "prepass: the report measures against the input; the temporary weight is gone")

-- quality as detail attributes (1 vs 2 threads: tests/recipes/test_canyon.sh
-- compares the canyon's game mesh byte for byte)
local qm = relaxed:uv_quality()
T.check(qm:has("uv_stretch_p95") and qm:has("uv_flipped"), "quality stored as detail attributes")

-- errors name the operation and the problem
T.raises(function() ground:project_uvs({ { "nowhere", ground }, { "east", ground } }) end, "group:nowhere", "a missing face group")
T.raises(function() g2:project_uvs({ { "west", ground, mode = "sideways" } }) end, "mode must be", "a bad mode")
T.raises(function() ground:remove("uv"):smooth_uvs {} end, "uv", "smoothing without uv")
T.raises(function() ground:project_uvs({ { "terrain", ground }, { "terrain", ground } }) end, "given twice", "a source twice")
-- a point uv (a grid's) is taken as every corner's
local pg = ground:smooth_uvs { iterations = 1 }
T.check(pg:attr("uv"):components() == 2 and #pg:attr("uv") == 3 * pg:face_count(), "a point uv is smoothed as corner uv")
T.done()
