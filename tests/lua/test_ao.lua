-- Ambient occlusion and sun light (issue 12): an open plane is 1, the inside
-- of a closed box 0, a floor darkens towards a wall; light is N . sun with
-- shadows; bad options are refused.
local S = require "strata"
local T = dofile "tests/lua/testlib.lua"

local plane = S.grid { size = { 10, 10 }, cells = { 10, 10 } }
local lo, hi = plane:ambient_occlusion({}):attr("ao"):range()
T.check(lo == 1 and hi == 1, ("an open plane: AO 1 everywhere (%g..%g)"):format(lo, hi))

local box = S.box { size = { 2, 2, 2 } }:subdivide { levels = 2, scheme = "bilinear" }:normals()
local inside = box:set("N", box:attr("N") * -1)
lo, hi = inside:ambient_occlusion({ distance = 100 }):attr("ao"):range()
T.check(lo == 0 and hi == 0, ("inside a closed box: AO 0 (%g..%g)"):format(lo, hi))

-- a floor (x from -10 to 10) beside a wall standing at x = 10
local floor = S.grid { size = { 20, 4 }, cells = { 40, 4 } }
local wall = S.grid { size = { 10, 4 }, cells = { 10, 4 } }:transform { rotate = { 0, 0, 90 }, translate = { 10, 5, 0 } }
local ao = floor:ambient_occlusion({ rays = 256, distance = 50, occluders = { wall } }):attr("ao"):totable()
local P = floor:attr("P"):totable()
local near, mid, far = {}, {}, {}
for i = 1, #ao do
  local x, z = P[3 * i - 2], P[3 * i]
  if math.abs(z) < 0.6 then
    if x > 8.9 and x < 9.6 then near[#near + 1] = ao[i]
    elseif x > 4.9 and x < 5.6 then mid[#mid + 1] = ao[i]
    elseif x < -9.4 then far[#far + 1] = ao[i] end
  end
end
local function mean(t) local s = 0; for _, v in ipairs(t) do s = s + v end; return s / #t end
T.check(#near > 0 and #mid > 0 and #far > 0, "samples near, at 5 m and far from the wall")
T.check(mean(near) < mean(mid) and mean(mid) < mean(far),
  ("the floor darkens towards the wall (%.3f < %.3f < %.3f)"):format(mean(near), mean(mid), mean(far)))
-- next to an infinite wall half the hemisphere's cosine-weighted sky is left: about 0.5
T.check(mean(near) > 0.4 and mean(near) < 0.65, ("at the wall's foot about half the sky (%.3f)"):format(mean(near)))

-- the same seed, the same values; another seed, other values
local a1 = floor:ambient_occlusion({ rays = 16, occluders = { wall } }):attr("ao")
local a2 = floor:ambient_occlusion({ rays = 16, occluders = { wall } }):attr("ao")
local a3 = floor:ambient_occlusion({ rays = 16, occluders = { wall }, seed = 5 }):attr("ao")
T.check(S.hash(a1) == S.hash(a2) and S.hash(a1) ~= S.hash(a3), "deterministic per seed")
print("ao hash " .. S.hash(floor:ambient_occlusion({ rays = 32, occluders = { wall } }):attr("ao")))

-- light: N . sun, 0 in the wall's shadow
-- (sun is the direction towards the sun: -x is away from the wall at x = 10)
local lit = floor:light({ sun = { -1, 1, 0 }, occluders = { wall } }):attr("light"):totable()
local shade = floor:light({ sun = { 1, 1, 0 }, occluders = wall }):attr("light"):totable()
local open_ok, shadow = true, 0
for i = 1, #lit do
  -- (points on the wall's own plane, x = 10, start inside it: left out)
  if P[3 * i - 2] < 9.99 and math.abs(lit[i] - math.sqrt(0.5)) > 1e-5 then open_ok = false end
  if shade[i] == 0 then shadow = shadow + 1 end
end
T.check(open_ok, "the sun behind the floor's open side: N . sun = cos 45 everywhere")
T.check(shadow > 0 and shadow < #shade, ("the sun behind the wall: the floor near it is in shadow (%d of %d points)"):format(shadow, #shade))

T.raises(function() plane:ambient_occlusion { rays = 0 } end, "rays", "rays >= 1")
T.raises(function() plane:light { sun = { 0, 0, 0 } } end, "non-zero", "a zero sun")
T.raises(function() plane:light {} end, "sun", "sun is required")
T.done()
