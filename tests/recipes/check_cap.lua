-- Run with --memory-cap 0.25: volumes over the cap are refused before anything
-- large is allocated, and one that fits stays under the cap (issue 4: "peak
-- memory stays within the cap"). The peak is the process's whole resident
-- peak (getrusage), so it includes the binary, Lua and OpenVDB's own setup.
local S = require "strata"
local core = require "strata.core"
local cap = 0.25 * 1024 ^ 3
local ball = S.sphere { radius = 20, segments = 32 }
-- 5 mm voxels on a 40 m sphere: billions of voxels
local ok, err = pcall(S.volume.from_mesh, ball, { voxel = 0.005 })
assert(not ok and tostring(err):find("the memory cap is", 1, true), "expected a refusal, got " .. tostring(err))
assert(tostring(err):find("smallest voxel size that fits", 1, true), "the refusal names a voxel size that fits")
-- a smooth blend whose widened bands would not fit is refused too
local v = S.volume.from_mesh(ball, { voxel = 0.25 })
local ok2, err2 = pcall(function() return v:union(S.volume.from_mesh(S.sphere { radius = 18, center = { 10, 0, 0 }, segments = 32 }, { voxel = 0.25 }), { smooth = 60 }) end)
assert(not ok2 and tostring(err2):find("smooth", 1, true), "expected a refusal of the blend, got " .. tostring(err2))
-- subdivision past the cap is refused from the counts alone
local ok3, err3 = pcall(function() return ball:subdivide { levels = 6 } end)
assert(not ok3 and tostring(err3):find("memory cap", 1, true), "expected a refusal of the subdivision, got " .. tostring(err3))
local peak = core.peak_memory()
print(("peak %.0f MB of a %.0f MB cap after refusals and a %d-voxel volume"):format(peak / 1048576, cap / 1048576, v:voxel_count()))
assert(peak < cap, ("peak memory %.0f MB is over the cap"):format(peak / 1048576))
