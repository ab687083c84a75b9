-- manifold_stages: the canyon's surface after every stage from to_mesh on,
-- as counts of non-manifold edges (shared by more than two faces) and open
-- edges, before and after welding coincident points (fuse at 10 micrometres),
-- so a defect is traced to the stage that makes it (issue 11). Prints JSON,
-- one object per stage, in order.
--   ./build/strata run bench/manifold_stages.lua --out /tmp/ms --quiet
require "strata" -- installs the registry's method tables
local R = require "strata.registry"
local M, V = R.methods.Mesh, R.methods.Volume
local weld = rawget(M, "fuse")
local rows = {}

local function report(stage, m)
  local e, w = m:edges(), weld(m, { distance = 1e-5 }):edges()
  rows[#rows + 1] = string.format(
    '{"stage": "%s", "faces": %d, "nonmanifold": %d, "open": %d, "welded_nonmanifold": %d, "welded_open": %d}',
    stage, m:face_count(), e.nonmanifold, e.open, w.nonmanifold, w.open)
end

for _, name in ipairs { "fuse", "keep_sourced", "crop", "subdivide", "displace" } do
  local f = rawget(M, name)
  M[name] = function(m, ...)
    local r, extra = f(m, ...)
    report(name, r)
    return r, extra
  end
end
local to_mesh = rawget(V, "to_mesh")
V.to_mesh = function(v, ...)
  local m = to_mesh(v, ...)
  report("to_mesh", m)
  return m
end

dofile "recipes/canyon.lua"
io.write("[", table.concat(rows, ",\n "), "]\n")
