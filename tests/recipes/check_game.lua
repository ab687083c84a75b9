-- The canyon's game mesh (issue 11): the budget met within 1 %, UVs present,
-- one manifold surface (welding the split UV seams back: no edge used by more
-- than two faces) whose open edges all lie on the level's border.
local S = require "strata"
local P = S.params { path = "", budget = 50000, size = 200 }
local m = S.load(P.path)
local function fail(msg) error(P.path .. ": " .. msg, 0) end
local n = m:face_count()
if math.abs(n - P.budget) > 0.01 * P.budget then fail(("%d triangles, budget %d"):format(n, P.budget)) end
if not m:has "uv" then fail("no uv (TEXCOORD_0)") end
local w = m:fuse { distance = 1e-5 }
local e = w:edges()
if e.nonmanifold > 0 then fail(e.nonmanifold .. " non-manifold edges") end
-- open edges: every one on the border
local pos = w:attr("P"):totable()
local count = {}
for f = 1, w:face_count() do
  local c = w:face(f)
  for k = 1, #c do
    local a, b = c[k], c[k % #c + 1]
    local key = a < b and (a * 4194304 + b) or (b * 4194304 + a)
    count[key] = (count[key] or 0) + 1
  end
end
local h, inside = P.size / 2, 0
for key, uses in pairs(count) do
  if uses == 1 then
    local a, b = key // 4194304, key % 4194304
    for _, p in ipairs { a, b } do
      local x, z = pos[3 * p - 2], pos[3 * p]
      -- crop keeps whole faces, so the border lies within a voxel of the line
      if math.abs(math.abs(x) - h) > 1 and math.abs(math.abs(z) - h) > 1 then inside = inside + 1 end
    end
  end
end
if inside > 0 then fail(inside .. " open-edge ends inside the level (holes)") end
print(("%s: %d triangles, %d open edges, all on the border, 0 non-manifold"):format(P.path, n, e.open))
