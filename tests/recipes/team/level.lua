-- A level split the way a team splits one (issue 15): this file wires the
-- stages; parts/layout.lua (the ground) and parts/vegetation.lua (the
-- scatter rules) are other people's files, required from this recipe's
-- folder; rock.obj is an input another tool wrote. tests/recipes/test_cache.sh
-- runs it to check what the stage cache recomputes after each kind of change.
local S = require "strata"
local layout = require "parts.layout"
local vegetation = require "parts.vegetation"

local P = S.params {
  size = 40,          -- metres per side
  cells = 40,         -- grid cells per side
  rock = 1.5,         -- metres of noise on the ground
  veg = {
    density = 0.3,    -- instances per m^2
    radius = 1.2,     -- metres between instances
  },
}

local ground = S.stage("layout", function() return layout.ground(P.size, P.cells) end)

local rocky = S.stage("rock", { ground }, function(g)
  local boulder = S.load "rock.obj" -- an input file: editing it re-runs this stage
  return { surface = g:displace_noise { kind = "fbm", amplitude = P.rock, frequency = 0.08, octaves = 3, seed = 2 },
           boulder = boulder, size = P.size }
end)

local plants = S.stage("scatter", { rocky }, function(r)
  return vegetation.scatter(r.surface, P.veg)
end)

S.stage("export", { rocky, plants }, function(r, p)
  local version = 1 -- test_cache edits this: the export alone re-runs, on cached inputs
  assert(tostring(p):match "^strata%.Points", "the plants are a strata.Points, got " .. tostring(p))
  assert(tostring(r.surface):match "^strata%.Mesh", "the ground is a strata.Mesh")
  assert(version > 0)
  r.surface:save(S.out "ground.ply")
  r.boulder:save(S.out "boulder.obj")
  p:save(S.out "plants.ply")
  S.preview(r.surface, p)
end)
