-- The scatter rules: owned by the vegetation artist.
local S = require "strata"
local M = {}
function M.scatter(surface, o)
  local inst = S.scatter(surface, { { name = "bush", density = o.density, radius = o.radius } }, { seed = 5 })
  return inst
end
return M
