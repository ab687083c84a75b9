-- Checks a mesh file's properties; used by the end-to-end tests.
-- strata run tests/recipes/check_mesh.lua -p path=FILE -p closed=true -p min_triangles=N [-p weld=true]
-- weld: glTF stores a vertex per distinct uv, so a closed mesh with uv seams
-- loads with coincident points; weld merges only points at the same position
-- (so a crack opened by displacing the two sides of a seam differently fails)
local S = require "strata"
local P = S.params { path = "", closed = true, min_triangles = 1, weld = false }
local m = S.load(P.path)
if P.weld then m = m:fuse { distance = 1e-6 } end
local function fail(msg) error(P.path .. ": " .. msg, 0) end
if m:face_count() < P.min_triangles then fail(("%d faces, expected at least %d"):format(m:face_count(), P.min_triangles)) end
if m:has_nonfinite() then fail("has NaN or Inf values") end
if P.closed then
  local e = m:edges()
  if not e.closed then
    fail(("not closed: %d open, %d non-manifold, %d misoriented edges"):format(e.open, e.nonmanifold, e.misoriented))
  end
  if m:signed_volume() <= 0 then fail("signed volume is not positive (faces point inward)") end
end
print(("%s: %s, closed=%s"):format(P.path, tostring(m), tostring(P.closed)))
