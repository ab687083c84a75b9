-- The ground: owned by the layout artist.
local S = require "strata"
local M = {}
function M.ground(size, cells)
  return S.grid { size = { size, size }, cells = { cells, cells } }
end
return M
