-- bench_registry: what the operation registry costs per call (lua/strata/registry.lua).
-- Each case is timed as the median of 5 runs of N calls; wall time from
-- core.now, CPU time from os.clock. "direct" calls the C binding with an
-- already-normalised options table (what the registry hands it), so
-- wrapped - direct is the parser's overhead. Prints one JSON line.
--   ./build/strata run bench/bench_registry.lua --out /tmp/br --quiet
local S = require "strata"
local R = require "strata.registry"
local core = require "strata.core"

local function time(n, fn)
  local walls, cpus = {}, {}
  for r = 1, 5 do
    local w0, c0 = core.now(), os.clock()
    fn(n)
    walls[r], cpus[r] = core.now() - w0, os.clock() - c0
  end
  table.sort(walls)
  table.sort(cpus)
  return walls[3] / n * 1e9, cpus[3] / n * 1e9
end

local m = S.box {}
local pts = { { 0, 0, 0 }, { 1, 0, 0 }, { 2, 0, 1 } }
local curve_op = R.find("S.curve")[1]
local sub_op = R.find("mesh:subdivide")[1]
local normalised = R.parse(curve_op, pts)
local direct_curve = core["S.curve"]

local cases = {
  { "raw_accessor_point_count", 1000000, function(n) for _ = 1, n do m:point_count() end end },
  { "direct_c_curve_3_points", 100000, function(n) for _ = 1, n do direct_curve(normalised) end end },
  { "wrapped_curve_3_points", 100000, function(n) for _ = 1, n do S.curve(pts) end end },
  { "parse_subdivide_2_options", 200000, function(n)
      local o = { levels = 2, scheme = "loop" }
      for _ = 1, n do R.parse(sub_op, o) end
    end },
  { "parse_grid_defaults", 200000, function(n)
      local op = R.find("S.grid")[1]
      for _ = 1, n do R.parse(op, nil) end
    end },
}

local parts = {}
for _, c in ipairs(cases) do
  collectgarbage()
  local wall, cpu = time(c[2], c[3])
  parts[#parts + 1] = string.format('"%s": {"calls": %d, "wall_ns_per_call": %.0f, "cpu_ns_per_call": %.0f}', c[1], c[2], wall, cpu)
end
io.write('{"bench": "registry", "operations": ', #R.list(), ', ', table.concat(parts, ", "), "}\n")
