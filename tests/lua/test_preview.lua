-- S.preview and S.view options: bad values are errors that name the option,
-- raised when called (without --preview too); good ones pass. The pixels are
-- tested in C (tests/c/test_preview.c).
local S = require "strata"
local T = dofile("tests/lua/testlib.lua")

local ground = S.grid { size = 20, cells = 4 } -- point attributes N and uv
local rocks = S.points { { 0, 0, 0 }, { 5, 0, 2 } }

T.raises(function() S.preview(ground, { false_colour = "no_such_mask" }) end,
  "S.preview: option 'false_colour' must name \"slope\" or a float point, vertex or face attribute of the meshes, got \"no_such_mask\"",
  "unknown attribute")
T.raises(function() S.preview(ground, { false_colour = "no_such_mask" }) end, "(they have: N, uv", "lists the attributes")
T.raises(function() S.view("v1", ground, { false_colour = "nope" }) end, "S.view 'v1': option 'false_colour'", "S.view checks it too")
T.raises(function() S.preview(ground, { elevation = 95 }) end, "option 'elevation' must be from -89 to 89, got 95", "elevation")
T.raises(function() S.preview(ground, { distance = -5 }) end, "option 'distance' must be more than 0, got -5", "negative distance")
T.raises(function() S.preview(ground, { distance = 0 }) end, "option 'distance' must be more than 0, got 0", "zero distance")
T.raises(function() S.preview(ground, { fov = 1 }) end, "option 'fov' must be more than 1 and less than 170, got 1", "fov too small")
T.raises(function() S.preview(ground, { fov = 170 }) end, "option 'fov' must be more than 1 and less than 170, got 170", "fov too large")
T.raises(function() S.preview(ground, { sun = { 30, 95 } }) end, "option 'sun'[2] (the elevation) must be from 0 to 90 degrees, got 95", "sun elevation")
T.raises(function() S.preview(ground, { sun = 30 }) end, "option 'sun' must be a list of 2 numbers", "sun needs two angles")
T.raises(function() S.preview(ground, { range = { 1, 0 } }) end, "option 'range' must be {low, high} with low < high", "range")
T.raises(function() S.preview(ground, { view = "top" }) end, "option 'view' must be one of perspective, map", "view")
T.raises(function() S.preview(ground, { exposure = 20 }) end, "option 'exposure' must be from -10 to 10", "exposure")
T.raises(function() S.preview(ground, { sky_rays = -1 }) end, "option 'sky_rays' must be a whole number from 0 to 64", "sky_rays")
T.raises(function() S.preview(ground, { target = { 1, 2 } }) end, "option 'target' must be a list of 3 numbers (got 2)", "target")
T.raises(function() S.preview(ground, { false_colur = "slope" }) end, "did you mean 'false_colour'?", "misspelt option")

-- good options pass (without --preview they are only checked)
T.check(pcall(S.view, "ok_slope", ground, rocks, { false_colour = "slope", range = { 0, 45 } }), "slope")
T.check(pcall(S.view, "ok_uv", ground, { false_colour = "uv" }), "an existing float attribute")
T.check(pcall(S.view, "ok_map", ground, { view = "map", sun = { 225, 45 }, exposure = -1 }), "map")
T.check(pcall(S.view, "ok_cam", ground, { target = { 0, 0, 0 }, distance = 40, fov = 30, azimuth = 0, elevation = 60 }), "camera")
T.check(pcall(S.view, "ok_ao", ground, { ao = "", sky_rays = 0 }), "no AO")

T.done()
