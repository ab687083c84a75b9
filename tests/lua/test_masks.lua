-- Material masks (issue 12): mesh:pack_masks, the mask and "_x" attributes in
-- glTF and PLY, and mesh:sample_image (painted masks read through the uvs).
local S = require "strata"
local T = dofile "tests/lua/testlib.lua"

local function near_all(got, want, tol, what)
  local ok = #got == #want
  for i = 1, #want do ok = ok and math.abs(got[i] - want[i]) <= tol end
  T.check(ok, what .. ": got {" .. table.concat(got, ", ") .. "}")
end

-- ---- pack_masks ----
local g = S.grid { size = { 2, 2 }, cells = { 1, 1 } } -- 4 points
local n = g:point_count()
local sand = S.array { 0, 0.5, 1, 2 }
local m = g:set("sand", sand):set("moss", S.array { -1, 0.25, 0.75, 1 })
local packed = m:pack_masks { r = "sand", g = "moss", a = S.array { 1, 1, 0, 0 }, labels = { a = "wet" } }
local mask = packed:attr("mask")
T.check(mask:components() == 4 and mask:type() == "float", "mask is float x4")
local v = mask:totable()
near_all({ v[1], v[2], v[3], v[4] }, { 0, 0, 0, 1 }, 0, "point 1: r, g (clamped up), b missing, a")
near_all({ v[13], v[14], v[15], v[16] }, { 1, 1, 0, 0 }, 0, "point 4: r clamped down to 1")
T.check(packed:attr("mask:sand", "detail"):totable()[1] == 0 and packed:attr("mask:moss", "detail"):totable()[1] == 1
  and packed:attr("mask:wet", "detail"):totable()[1] == 3, "labels as int details <name>:<label> = channel")
T.check(packed:attr("mask:b", "detail") == nil, "an absent channel has no label")
local repacked = packed:pack_masks { b = "sand" }
T.check(repacked:attr("mask:moss", "detail") == nil and repacked:attr("mask:sand", "detail"):totable()[1] == 2,
  "a new pack replaces the old labels")
T.raises(function() m:pack_masks {} end, "give at least one channel", "no channel")
T.raises(function() m:pack_masks { r = "nope" } end, "attribute 'nope' not found", "a missing attribute")
T.raises(function() m:pack_masks { r = S.array { 1, 2 } } end, "mesh:pack_masks", "an Array of the wrong length")
T.raises(function() m:pack_masks { r = "sand", labels = { r = "two words" } } end, "without spaces", "a label with a space")
T.raises(function() m:pack_masks { r = "sand", labels = { g = "x" } } end, "labels.g names channel g", "a label of no channel")
T.raises(function() m:pack_masks { r = "sand", g = "sand" } end, "both labelled 'sand'", "one label twice")

-- ---- glTF: COLOR_1 and "_x" attributes round trip ----
local wet = S.array { 0.1, 0.2, 0.3, 0.4 }
local out = packed:set("_wetness", wet)
out:save(S.out "masks.glb")
local back = S.load(S.out "masks.glb")
T.check(back:attr("mask") ~= nil and back:attr("_wetness") ~= nil, "COLOR_1 and _WETNESS read back")
T.check(back:attr("mask:sand", "detail"):totable()[1] == 0 and back:attr("mask:wet", "detail"):totable()[1] == 3,
  "the channel names read back")
do
  -- glTF vertices are the points here (one uv per point): compare by position
  local P0, P1 = packed:attr("P"):totable(), back:attr("P"):totable()
  local m0, m1, w1 = mask:totable(), back:attr("mask"):totable(), back:attr("_wetness"):totable()
  local ok = true
  for i = 0, n - 1 do
    for j = 0, n - 1 do
      if P0[3 * i + 1] == P1[3 * j + 1] and P0[3 * i + 3] == P1[3 * j + 3] then
        for k = 1, 4 do ok = ok and m0[4 * i + k] == m1[4 * j + k] end
        ok = ok and math.abs(w1[j + 1] - wet:totable()[i + 1]) < 1e-7
      end
    end
  end
  T.check(ok, "mask and _wetness values survive the glTF round trip")
end

-- ---- PLY: a point cloud with vectors, scalars and a name table ----
local pts = S.points { { 0, 0, 0 }, { 1, 2, 3 } }
  :set("orient", S.array(2, 4, 0.5)):set("scale", S.array { 1.5, 2 }):set("up", S.array(2, 3, 1))
local tagged = packed:set("_wetness", wet)
tagged:save(S.out "masks.ply")
pts:save(S.out "points.ply")
local pb = S.load(S.out "points.ply")
T.check(pb:point_count() == 2 and pb:attr("orient"):components() == 4 and pb:attr("up"):components() == 3
  and pb:attr("scale"):totable()[2] == 2, "a point cloud's attributes read back from PLY")
local mb = S.load(S.out "masks.ply")
T.check(mb:attr("mask"):components() == 4 and mb:attr("mask:wet", "detail"):totable()[1] == 3,
  "PLY keeps the mask and its labels (header comments)")

-- ---- sample_image: a 2x2 image, red green / blue white (alpha 128) ----
local img = "../data/masks_2x2.png" -- relative paths are the recipe folder's (tests/lua)
local quad = S.mesh { points = { { 0, 0, 0 }, { 1, 0, 0 }, { 1, 0, 1 }, { 0, 0, 1 } }, faces = { { 1, 2, 3, 4 } } }
-- pixel centres, strata's uv (origin bottom-left): (0.25, 0.25) is the bottom-left pixel
local at = { 0.25, 0.25, 0.75, 0.25, 0.75, 0.75, 0.25, 0.75 }
local uvq = quad:set("uv", S.array(4, 2, 0):map(function(i) return at[2 * i - 1], at[2 * i] end))
local function sampled(mesh, opts)
  return mesh:sample_image(img, opts):attr(opts.name or "paint"):totable()
end
-- flip_v (default): bottom-left blue, bottom-right white, top-right green, top-left red
near_all(sampled(uvq, { channel = "r" }), { 0, 1, 0, 1 }, 0, "red, v upwards from the bottom row")
near_all(sampled(uvq, { channel = "b" }), { 1, 1, 0, 0 }, 0, "blue, v upwards")
near_all(sampled(uvq, { channel = "g", flip_v = false }), { 0, 1, 1, 0 }, 0, "green, flip_v = false: v downwards from the top")
near_all(sampled(uvq, { channel = "a", name = "alpha" }), { 1, 128 / 255, 1, 1 }, 1e-6, "alpha")
near_all(sampled(uvq, { channel = "luma" }), { 0.0722, 1, 0.7152, 0.2126 }, 1e-6, "luma (Rec. 709)")
-- bilinear: the image's centre is the mean of the four pixels; repeat vs clamp at an edge
local mid = quad:set("uv", S.array(4, 2, 0.5))
near_all(sampled(mid, { channel = "r" }), { 0.5, 0.5, 0.5, 0.5 }, 1e-6, "bilinear at the centre")
local edge = quad:set("uv", S.array(4, 2, 0):map(function() return 0, 0.25 end)) -- left edge of the bottom row
near_all(sampled(edge, { channel = "r", wrap = "clamp" }), { 0, 0, 0, 0 }, 1e-6, "clamp holds the edge pixel (blue)")
near_all(sampled(edge, { channel = "r", wrap = "repeat" }), { 0.5, 0.5, 0.5, 0.5 }, 1e-6, "repeat blends with the far side (white)")
-- vertex uvs: each corner samples its own uv, a point the mean of its corners
local tris = S.mesh { points = { { 0, 0, 0 }, { 1, 0, 0 }, { 1, 0, 1 }, { 0, 0, 1 } }, faces = { { 1, 2, 3 }, { 1, 3, 4 } } }
local cuv = S.array(6, 2, 0):map(function(i)
  if i == 1 then return 0.25, 0.25 end -- point 1 in face 1: blue (b = 1)
  if i == 4 then return 0.25, 0.75 end -- point 1 in face 2: red (b = 0)
  return 0.75, 0.25                     -- white elsewhere
end)
local vt = tris:set("uv", cuv, "vertex")
near_all(sampled(vt, { channel = "b" }), { 0.5, 1, 1, 1 }, 1e-6, "a seam point: the mean of its corners' samples")
-- errors name the file
T.raises(function() uvq:sample_image("../data/nope.png") end, "nope.png", "a missing image")
T.raises(function() quad:sample_image(img) end, "no float point or vertex attribute 'uv'", "no uvs")
T.raises(function() uvq:sample_image(img, { channel = "x" }) end, "option 'channel' must be one of", "a bad channel")

T.done()
