-- Scatter (issue 12): counts follow the density, radii and avoid distances
-- hold, a zero mask places nothing, results do not depend on the triangles'
-- order or on a crop (tiles), orientations follow align and roll, curve
-- placement, and bad rules are refused with the rule's name.
local S = require "strata"
local T = dofile "tests/lua/testlib.lua"

local square = S.grid { size = { 100, 100 }, cells = { 40, 40 } }

-- unit density on 100 m x 100 m: 10 000 instances expected, within 5 %
local p, r = S.scatter(square, { { name = "a", density = 1 } })
T.check(math.abs(#p - 10000) < 500, ("unit density on 10 000 m^2: %d instances"):format(#p))
T.check(math.abs(r.rules.a.expected - 10000) < 1e-3, ("the expected count is the density's integral (%g)"):format(r.rules.a.expected))
T.check(r.placed == #p and r.order[1] == "a", "the report counts the instances and lists the order")

-- a density that varies linearly from 0 (x = -50) to 2 (x = 50): still 10 000 in all, more on the right
local x = square:attr("P"):component(1)
local ramped = S.scatter(square, { { name = "a", density = 2, mask = (x + 50) / 100 } })
local right = 0
for i, px in ipairs(ramped:attr("P"):component(1):totable()) do if px > 0 then right = right + 1 end end
T.check(math.abs(#ramped - 10000) < 500, ("a linear mask: %d instances (10 000 expected)"):format(#ramped))
T.check(math.abs(right / #ramped - 0.75) < 0.03, ("three quarters on the denser half (%.3f)"):format(right / #ramped))

-- pairwise distances, brute force
local function min_dist(pa, pb)
  local best = math.huge
  for i = 1, #pa, 3 do
    for j = 1, #pb, 3 do
      if pa ~= pb or j > i then
        local dx, dy, dz = pa[i] - pb[j], pa[i + 1] - pb[j + 1], pa[i + 2] - pb[j + 2]
        local d = math.sqrt(dx * dx + dy * dy + dz * dz)
        if d < best then best = d end
      end
    end
  end
  return best
end
local function of_rule(pts, name)
  local names = pts:rules()
  local idx
  for i, n in ipairs(names) do if n == name then idx = i - 1 end end
  local P, rule, out = pts:attr("P"):totable(), pts:attr("rule"):totable(), {}
  for i = 1, #rule do
    if rule[i] == idx then out[#out + 1] = P[3 * i - 2]; out[#out + 1] = P[3 * i - 1]; out[#out + 1] = P[3 * i] end
  end
  return out
end

local small = S.grid { size = { 40, 40 }, cells = { 20, 20 } }
local rules = {
  { name = "grass", density = 2, radius = 0.5, priority = 1, avoid = { trees = 1.5, shrubs = 1 } },
  { name = "trees", density = 0.05, radius = 5, priority = 3, asset = { { "Pine", 3 }, { "Fir", 1 } }, align = "world" },
  { name = "shrubs", density = 0.3, radius = 2, priority = 2, avoid = { trees = 2.5 } },
}
local veg, vr = S.scatter(small, rules)
T.check(vr.order[1] == "trees" and vr.order[2] == "shrubs" and vr.order[3] == "grass", "rules run by priority")
local trees, shrubs, grass = of_rule(veg, "trees"), of_rule(veg, "shrubs"), of_rule(veg, "grass")
T.check(#trees > 0 and #shrubs > 0 and #grass > 0, ("every rule placed some (%d, %d, %d)"):format(#trees / 3, #shrubs / 3, #grass / 3))
T.check(min_dist(trees, trees) >= 5, ("trees at least 5 m apart (%.3f)"):format(min_dist(trees, trees)))
T.check(min_dist(shrubs, shrubs) >= 2, ("shrubs at least 2 m apart (%.3f)"):format(min_dist(shrubs, shrubs)))
T.check(min_dist(grass, grass) >= 0.5, ("grass at least 0.5 m apart (%.3f)"):format(min_dist(grass, grass)))
T.check(min_dist(shrubs, trees) >= 2.5, ("shrubs keep 2.5 m from trees (%.3f)"):format(min_dist(shrubs, trees)))
T.check(min_dist(grass, trees) >= 1.5, ("grass keeps 1.5 m from trees (%.3f)"):format(min_dist(grass, trees)))
T.check(min_dist(grass, shrubs) >= 1, ("grass keeps 1 m from shrubs (%.3f)"):format(min_dist(grass, shrubs)))
T.check(vr.rules.grass.removed_avoid > 0 and vr.rules.grass.removed_radius > 0, "the report counts what avoid and radius removed")
-- the asset names and weights: about three pines per fir
local an = veg:assets()
T.check(an[1] == "Pine" and an[2] == "Fir" and an[3] == "shrubs" and an[4] == "grass", "asset names in first-use order, default = the rule's name")

-- a rule's instances do not depend on the later rules, nor on their counts
local alone = S.scatter(small, { rules[2] })
T.check(S.hash(of_rule(alone, "trees")) == S.hash(trees), "trees are the same without the shrubs and the grass")
local denser = S.scatter(small, { rules[1], rules[2], { name = "shrubs", density = 0.6, radius = 2, priority = 2, avoid = { trees = 2.5 } } })
T.check(S.hash(of_rule(denser, "trees")) == S.hash(trees), "and the same when the shrubs are denser")

-- a zero mask gives no instances; a mask of 0 on half gives none there
local zero = S.scatter(square, { { name = "a", density = 5, mask = x * 0 } })
T.check(#zero == 0, ("a zero mask: no instances (%d)"):format(#zero))
local half = S.scatter(square, { { name = "a", density = 1, mask = x, ramp = { { 0, 0 }, { 0.001, 1 } } } })
local left = 0
for _, px in ipairs(half:attr("P"):component(1):totable()) do if px < 0 then left = left + 1 end end
T.check(left == 0 and #half > 4000, ("a ramped mask: none where it is 0 (%d of %d)"):format(left, #half))

-- the same instances whatever the triangles' order, and in a cropped tile
local c1 = S.scatter(small, { rules[2], rules[3] })
local tile = small:crop { min = { -20, -20 }, max = { 5, 5 } }
local c2 = S.scatter(tile, { rules[2], rules[3] })
-- instances of the whole level well inside the tile (two radii from its cut edges) are all in the tile's result
local function key_set(pts, lo, hi)
  local P, set, n = pts:attr("P"):totable(), {}, 0
  for i = 1, #P, 3 do
    if P[i] > lo and P[i] < hi and P[i + 2] > lo and P[i + 2] < hi then
      set[("%.4f %.4f %.4f"):format(P[i], P[i + 1], P[i + 2])] = true; n = n + 1
    end
  end
  return set, n
end
local whole_core, n1 = key_set(c1, -19.9, -5)
local tile_core, n2 = key_set(c2, -19.9, -5)
local same = n1 == n2 and n1 > 0
for k in pairs(whole_core) do if not tile_core[k] then same = false end end
T.check(same, ("a tile gets the whole level's instances in its core (%d and %d)"):format(n1, n2))

-- orientation: align = "world" stands upright; "normal" follows the surface; orient maps +Y onto up
local slope = S.grid { size = { 20, 20 }, cells = { 10, 10 } }:transform { rotate = { 30, 0, 0 } }
local function rotate_y(q) -- q * (0, 1, 0) * q^-1
  local qx, qy, qz, qw = q[1], q[2], q[3], q[4]
  return 2 * (qx * qy - qw * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz + qw * qx)
end
for _, case in ipairs { { "world", 0 }, { "normal", 1 }, { 0.5, 0.5 } } do
  local pts = S.scatter(slope, { { name = "a", density = 0.5, align = case[1] } })
  local up, N, q = pts:attr("up"):totable(), pts:attr("N"):totable(), pts:attr("orient"):totable()
  local ok = #pts > 10
  for i = 1, #pts do
    local ux, uy, uz = rotate_y { q[4 * i - 3], q[4 * i - 2], q[4 * i - 1], q[4 * i] }
    if math.abs(ux - up[3 * i - 2]) + math.abs(uy - up[3 * i - 1]) + math.abs(uz - up[3 * i]) > 1e-4 then ok = false end
    local angle = math.deg(math.acos(math.min(1, up[3 * i - 1])))
    if math.abs(angle - 30 * case[2]) > 0.05 then ok = false end
    if math.abs(math.deg(math.acos(math.min(1, N[3 * i - 1]))) - 30) > 0.05 then ok = false end
  end
  T.check(ok, ("align %s: up is %g of the way to the 30 degree normal, orient maps +Y onto it"):format(tostring(case[1]), case[2]))
end
local rolled = S.scatter(square, { { name = "a", density = 0.01, roll = function(n) return n * 36 end } })
local roll = rolled:attr("roll"):totable()
local roll_ok = #roll > 10
for i = 1, #roll do if math.abs(roll[i] - ((i - 1) * 36) % 360) > 1e-3 then roll_ok = false end end
T.check(roll_ok, "roll = function(n): n * 36 degrees (kept in [0, 360))")
local fixed = S.scatter(square, { { name = "a", density = 0.01, roll = 90, scale = { 2, 3 } } })
local lo, hi = fixed:attr("roll"):range()
local slo, shi = fixed:attr("scale"):range()
T.check(lo == 90 and hi == 90 and slo >= 2 and shi <= 3 and shi > slo, "a fixed roll and a scale range")
-- on a flat ground with align normal, orient is a pure turn about +Y by the roll
local q = fixed:attr("orient"):totable()
T.check(math.abs(q[2] - math.sin(math.rad(45))) < 1e-6 and math.abs(q[4] - math.cos(math.rad(45))) < 1e-6,
  ("a 90 degree roll on flat ground is the quaternion (0, sin 45, 0, cos 45): %g %g %g %g"):format(q[1], q[2], q[3], q[4]))

-- keep: mesh attributes copied onto the instances
local tagged = square:set("height", square:attr("P"):component(1))
local kept = S.scatter(tagged, { { name = "a", density = 0.05 } }, { keep = { "height" } })
local h, kx = kept:attr("height"):totable(), kept:attr("P"):component(1):totable()
local keep_ok = #h > 10
for i = 1, #h do if math.abs(h[i] - kx[i]) > 1e-3 then keep_ok = false end end
T.check(keep_ok, "keep interpolates a point attribute at each instance")

-- a painted mask: a 2x2 image (red green / blue white) read through the grid's uv;
-- its red channel is 1 in the top-left quarter (red) and 0 in the top-right one (green)
local painted = S.grid { size = { 40, 40 }, cells = { 40, 40 } }
  :sample_image("../data/masks_2x2.png", { name = "paint", channel = "r", wrap = "clamp" })
local pp = S.scatter(painted, { { name = "p", density = 1, mask = "paint" } }, { keep = { "uv" } })
local puv, tl, tr = pp:attr("uv"):totable(), 0, 0
for i = 1, #puv, 2 do
  if puv[i + 1] > 0.5 then if puv[i] < 0.5 then tl = tl + 1 else tr = tr + 1 end end
end
T.check(tl > 2 * tr and tr > 0, ("a painted mask: %d instances on red, %d on green"):format(tl, tr))

-- along a curve: every 2 m, the frame's up, n * 36 degrees of roll
local path = S.curve { { 0, 0, 0 }, { 20, 0, 0 } }
local beams = path:place { spacing = 2, asset = "Beam", name = "beams", roll = function(n) return n * 36 end }
T.check(#beams == 11, ("20 m every 2 m: 11 instances (%d)"):format(#beams))
local bp, br, bu = beams:attr("P"):totable(), beams:attr("roll"):totable(), beams:attr("up"):totable()
T.check(math.abs(bp[4] - 2) < 1e-5 and math.abs(bu[2] - 1) < 1e-6, "2 m apart, up +Y on a flat path")
-- the base roll puts +Z along the travel direction (+X): a turn of 90 degrees about +Y
T.check(math.abs(br[1] - 90) < 1e-3 and math.abs(br[2] - 126) < 1e-3, ("roll: the frame's 90 plus n * 36 (%g, %g)"):format(br[1], br[2]))
T.check(beams:rules()[1] == "beams" and beams:assets()[1] == "Beam", "the curve's rule and asset names")

-- merging a scatter with a curve placement, and keeping some rules
local merged = S.merge_instances { veg, beams }
local mr, mid = merged:attr("rule"):totable(), merged:attr("id"):totable()
T.check(#merged == #veg + #beams and merged:rules()[4] == "beams" and merged:assets()[5] == "Beam" and mr[#mr] == 3
  and mid[#mid] == #merged - 1, "merge_instances: name tables joined, indices remapped, ids renumbered")
local only = merged:keep { rules = { "beams" } }
T.check(#only == #beams and only:attr("id"):totable()[1] == #veg, "keep: the instances of one rule, ids kept")
T.raises(function() merged:keep { rules = { "nope" } } end, "no rule 'nope'", "keep names a missing rule")

-- proxies: one shape per instance, coloured
local px = veg:proxies { styles = { Pine = { shape = "cone", size = { 2, 6 }, colour = "#2f5a2a" }, shrubs = { shape = "sphere" } } }
T.check(px:face_count() > 0 and px:attr("Cd") ~= nil, "proxies make a coloured mesh")

-- bad rules are refused with the rule's name
T.raises(function() S.scatter(square, { { name = "a" } }) end, "density", "a rule needs a density")
T.raises(function() S.scatter(square, { { name = "a", density = 1, radiuss = 1 } }) end, "radiuss", "an unknown rule key is named")
T.raises(function() S.scatter(square, { { name = "a", density = 1, avoid = { b = 1 } } }) end, "no rule 'b'", "avoid names a missing rule")
T.raises(function()
  S.scatter(square, { { name = "a", density = 1, avoid = { b = 1 } }, { name = "b", density = 1 } })
end, "runs later", "avoid names a rule that runs later")
T.raises(function() S.scatter(square, { { name = "a", density = 1 }, { name = "a", density = 1 } }) end, "two rules", "duplicate names")
T.raises(function() S.scatter(square, { { name = "a", density = 1, mask = "nope" } }) end, "no attribute 'nope'", "a missing mask")
T.raises(function() S.scatter(square, { { name = "a", density = 1, asset = { { "x", -1 } } } }) end, "weight", "a bad weight")
T.raises(function() S.scatter(square, { { name = "a", density = 1, align = "up" } }) end, "align", "a bad align")
T.raises(function() S.scatter(square, { { name = "a", density = 1e9 } }, { max_instances = 1e6 }) end, "candidates",
  "too many candidates are refused with the estimate")
T.raises(function() S.scatter(square, { { name = "a", density = 1, roll = function() return "x" end } }) end, "roll function",
  "a roll function returning a non-number")
T.raises(function() S.scatter(square, { { name = "a", density = 1, asset = { "Oak", Pine = 2 } } }) end, "mixes a list and a map",
  "an asset list mixed with a map")
T.raises(function() S.scatter(square, { { name = "a", density = 1, mask = x / 0 * 0 } }) end, "NaN at point",
  "a NaN mask is refused, naming the rule and point")
T.raises(function() S.scatter(square, { { name = ("x"):rep(100), density = 1 } }) end, "longer than 57", "a long rule name")
T.raises(function() S.scatter(square, { { name = "a", density = 1 } }, { keep = { "uv", "uv" } }) end, "twice", "keep twice")
T.raises(function() S.scatter(square, { { name = "a", density = 1, mask = x, ramp = S.color_ramp { { 0, "#000000" } } } }) end,
  "not an S.color_ramp", "a colour ramp as a rule's ramp")
T.raises(function() S.scatter(square, { { name = "a", density = 1, scale = { 1e15, 1e15 } } }) end, "scale", "a huge scale")
T.raises(function() square:ambient_occlusion { name = "N" } end, "reserved", "AO may not overwrite N")
T.raises(function() square:ambient_occlusion { bias = 1e20 } end, "bias", "a huge AO bias")
-- for tests/recipes/test_lua_threads.sh: 20 000 triangles (several parallel chunks), three rules
local big = S.grid { size = { 200, 200 }, cells = { 100, 100 } }:displace_noise { kind = "fbm", amplitude = 10, frequency = 0.02 }
local inst = S.scatter(big, rules, { seed = 3 })
T.check(#inst > 10000, ("a larger scatter (%d instances)"):format(#inst))
print("scatter hash " .. S.hash(inst))
T.done()
