-- The canyon's surface after keep_sourced and crop: no bottom left (facing
-- straight down over the whole level) and no wall along the border (points
-- stacked far below others in the same square metre of the border). Tunnel
-- ceilings and the arch's underside face down too, but cover far less of the
-- level than the bottom did; canyon banks are slopes, not 5 m stacks.
local S = require "strata"
local P = S.params { path = "", size = 200 }
local m = S.load(P.path):normals()
local function fail(msg) error(P.path .. ": " .. msg, 0) end
local pos, nrm = m:attr "P", m:attr "N"
local down = 0
for i = 1, #nrm do if nrm[i][2] < -0.9 then down = down + 1 end end
local top, border = {}, {}
for i = 1, #pos do
  local p = pos[i]
  if math.abs(math.abs(p[1]) - P.size / 2) < 1 or math.abs(math.abs(p[3]) - P.size / 2) < 1 then
    local key = math.floor(p[1]) .. "," .. math.floor(p[3])
    top[key] = math.max(top[key] or -math.huge, p[2])
    border[#border + 1] = { key, p[2] }
  end
end
local stacked = 0
for _, b in ipairs(border) do if top[b[1]] - b[2] > 5 then stacked = stacked + 1 end end
if down > 0.05 * #pos then fail(("%d of %d points face straight down: the bottom is still there"):format(down, #pos)) end
if stacked > 0 then fail(("%d of %d border points lie 5 m or more below the ground there: the walls are still there"):format(stacked, #border)) end
if m:edges().open == 0 then fail("the surface is closed: walls or bottom are still there") end
print(("%s: %d points, %d facing down, %d border points, none under the ground"):format(P.path, #pos, down, #border))
