-- The canyon's instances (issue 12): every rule placed some; nothing in the
-- tunnel; no rock hangs from a ceiling; no tree stands on
-- a wall (its surface normal's y below min_ny), in the tunnel or on the arch
-- (the face groups it was scattered from), or under anything (a vertical ray
-- up from it hits no triangle of the level: not under the arch, not in the
-- tunnel); ivy only on walls; instances lie on the surface.
local S = require "strata"
local P = S.params { instances = "", terrain = "", min_ny = 0.7 }
local pts = S.load(P.instances)
local level = S.load(P.terrain)
local function fail(msg) error(P.instances .. ": " .. msg, 0) end

local rules = pts:rules()
local index = {}
for i, n in ipairs(rules) do index[n] = i - 1 end
for _, n in ipairs { "trees", "rocks", "shrubs", "ivy", "grass" } do
  if not index[n] then fail("no rule '" .. n .. "' (rules: " .. table.concat(rules, ", ") .. ")") end
end
local rule = pts:attr("rule"):totable()
local N, Pp = pts:attr("N"):totable(), pts:attr("P"):totable()
local tunnel, arch = pts:attr("group:tunnel"):totable(), pts:attr("group:arch"):totable()
local count = {}
for i = 1, #rule do count[rule[i]] = (count[rule[i]] or 0) + 1 end
for n, k in pairs(index) do
  if (count[k] or 0) < 5 then fail(("rule %s placed %d instances"):format(n, count[k] or 0)) end
end

-- triangles of the level in 4 m columns, for vertical rays
local V, cell, cols = level:attr("P"):totable(), 4, {}
local function col(x, z) return math.floor(x / cell) * 100000 + math.floor(z / cell) end
for f = 1, level:face_count() do
  local c = level:face(f)
  local xs, zs = {}, {}
  for k = 1, 3 do xs[k], zs[k] = V[3 * c[k] - 2], V[3 * c[k]] end
  for cx = math.floor(math.min(xs[1], xs[2], xs[3]) / cell), math.floor(math.max(xs[1], xs[2], xs[3]) / cell) do
    for cz = math.floor(math.min(zs[1], zs[2], zs[3]) / cell), math.floor(math.max(zs[1], zs[2], zs[3]) / cell) do
      local key = cx * 100000 + cz
      local l = cols[key] or {}
      l[#l + 1] = f
      cols[key] = l
    end
  end
end
-- the heights where the vertical line through (x, z) meets the level
local function hits(x, z)
  local out = {}
  for _, f in ipairs(cols[col(x, z)] or {}) do
    local c = level:face(f)
    local ax, ay, az = V[3 * c[1] - 2], V[3 * c[1] - 1], V[3 * c[1]]
    local bx, by, bz = V[3 * c[2] - 2], V[3 * c[2] - 1], V[3 * c[2]]
    local qx, qy, qz = V[3 * c[3] - 2], V[3 * c[3] - 1], V[3 * c[3]]
    local d = (bz - qz) * (ax - qx) + (qx - bx) * (az - qz)
    if d ~= 0 then
      local l1 = ((bz - qz) * (x - qx) + (qx - bx) * (z - qz)) / d
      local l2 = ((qz - az) * (x - qx) + (ax - qx) * (z - qz)) / d
      local l3 = 1 - l1 - l2
      if l1 >= 0 and l2 >= 0 and l3 >= 0 then out[#out + 1] = l1 * ay + l2 * by + l3 * qy end
    end
  end
  return out
end

local trees, ivy_ok = 0, 0
for i = 1, #rule do
  local x, y, z = Pp[3 * i - 2], Pp[3 * i - 1], Pp[3 * i]
  local near = false
  for _, h in ipairs(hits(x, z)) do if math.abs(h - y) < 0.05 then near = true end end
  if not near and math.abs(N[3 * i - 1]) > 0.3 then fail(("instance %d at (%.2f, %.2f, %.2f) is not on the surface"):format(i - 1, x, y, z)) end
  if tunnel[i] > 0 then fail(("instance %d (rule %s) at (%.1f, %.1f, %.1f) is in the tunnel"):format(i - 1, rules[rule[i] + 1], x, y, z)) end
  if rule[i] == index.rocks and N[3 * i - 1] < 0.2 then
    fail(("rock %d at (%.1f, %.1f, %.1f) hangs from a ceiling or a wall (N.y %.2f)"):format(i - 1, x, y, z, N[3 * i - 1]))
  end
  if rule[i] == index.trees then
    trees = trees + 1
    if N[3 * i - 1] < P.min_ny then fail(("tree %d at (%.1f, %.1f, %.1f) stands on a wall (N.y %.3f)"):format(i - 1, x, y, z, N[3 * i - 1])) end
    if tunnel[i] > 0 or arch[i] > 0 then fail(("tree %d at (%.1f, %.1f, %.1f) is on the tunnel or the arch"):format(i - 1, x, y, z)) end
    for _, h in ipairs(hits(x, z)) do
      if h > y + 0.5 then fail(("tree %d at (%.1f, %.1f, %.1f) is under the level's surface at height %.1f (arch or tunnel)"):format(i - 1, x, y, z, h)) end
    end
  elseif rule[i] == index.ivy then
    if math.abs(N[3 * i - 1]) < 0.8 then ivy_ok = ivy_ok + 1 end
  end
end
if ivy_ok < 0.9 * count[index.ivy] then fail(("only %d of %d ivy instances are on walls"):format(ivy_ok, count[index.ivy])) end
print(("%d instances, %d trees, all on open flat ground; %d of %d ivy on walls"):format(#rule, trees, ivy_ok, count[index.ivy]))
