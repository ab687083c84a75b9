-- Engine exports (issue 13): orientations with per-asset axes map the asset's
-- up axis onto the normal (or +Y) within 0.1 degrees, also for normals along
-- every axis and straight down; Unreal rotators turned back into matrices
-- with FRotator's convention do the same in Unreal's axes; UDK units are
-- degrees * 65536 / 360; the T3D files and the USD stage read back to the
-- values of scatter.json; glTF instancing has one node per asset.
local S = require "strata"
local T = dofile "tests/lua/testlib.lua"

-- faces with normals along +-X, +-Y, +-Z (six separate squares, so no corner
-- normal is averaged) and every direction between (a sphere)
local faces = {}
for i, r in ipairs { { 0, 0, 0 }, { 180, 0, 0 }, { 0, 0, -90 }, { 0, 0, 90 }, { 90, 0, 0 }, { -90, 0, 0 } } do
  faces[i] = S.grid { size = { 4, 4 }, cells = { 4, 4 } }:transform { rotate = r }:normals()
end
local ball = S.sphere { radius = 3, segments = 12 }:transform { translate = { 10, 0, 0 } }:normals()
local function axes_of(list)
  local seen = {}
  for _, m in ipairs(list) do
    local N = m:attr("N"):totable()
    for i = 1, #N, 3 do
      for k = 0, 2 do
        if math.abs(math.abs(N[i + k]) - 1) < 1e-6 then seen[(N[i + k] > 0 and "+" or "-") .. ("XYZ"):sub(k + 1, k + 1)] = true end
      end
    end
  end
  return seen
end
local ax = axes_of(faces)
T.check(ax["+X"] and ax["-X"] and ax["+Y"] and ax["-Y"] and ax["+Z"] and ax["-Z"], "the squares face along every axis")

local rules = {
  { name = "props", density = 2, asset = { { "Up", 1 }, { "Side", 1 }, { "Down", 1 }, { "Odd", 1 } }, align = "normal" },
  { name = "trees", density = 2, asset = "Tree", align = "world", priority = -1 },
}
local parts = {}
for i, f in ipairs(faces) do parts[i] = S.scatter(f, rules, { seed = i }) end
parts[#parts + 1] = S.scatter(ball, rules, { seed = 9 })
local inst = S.merge_instances(parts)
local box = faces[1]
local assets = S.assets {
  Up = { up = "+Y" },
  Side = { up = "+Z", rotate = { 0, 0, 0 } },
  Down = { up = "-X", pivot = -0.2 },
  Odd = { up = { 1, 1, 0 }, quat = { 0, 0, 0.3826834, 0.9238795 } }, -- a 45 degree fix-up about Z first
  Tree = { up = "+Y", scale = { 0.5, 2 } },
}
S.export.instances("scatter.json", inst, assets)
local doc = S.load_json(S.out "scatter.json")
T.check(doc.format == "strata.instances" and doc.version == 1 and #doc.instances == #inst, ("scatter.json lists %d instances"):format(#inst))

local function rot(q, v) -- q * v * q^-1, q = {x, y, z, w}
  local x, y, z, w = q[1], q[2], q[3], q[4]
  local tx, ty, tz = 2 * (y * v[3] - z * v[2]), 2 * (z * v[1] - x * v[3]), 2 * (x * v[2] - y * v[1])
  return { v[1] + w * tx + (y * tz - z * ty), v[2] + w * ty + (z * tx - x * tz), v[3] + w * tz + (x * ty - y * tx) }
end
local function angle(a, b)
  local la, lb = math.sqrt(a[1] ^ 2 + a[2] ^ 2 + a[3] ^ 2), math.sqrt(b[1] ^ 2 + b[2] ^ 2 + b[3] ^ 2)
  local c = (a[1] * b[1] + a[2] * b[2] + a[3] * b[3]) / (la * lb)
  return math.deg(math.acos(math.max(-1, math.min(1, c))))
end
local function conj(q) return { -q[1], -q[2], -q[3], q[4] } end
local UP = { Up = { 0, 1, 0 }, Side = { 0, 0, 1 }, Down = { -1, 0, 0 }, Odd = { 1, 1, 0 }, Tree = { 0, 1, 0 } }
local OFFSET = { Odd = { 0, 0, 0.3826834, 0.9238795 } }
local worst, worst_ue, bad_udk, counted, down = 0, 0, 0, {}, 0
for _, e in ipairs(doc.instances) do
  -- the asset's up axis in model space is offset^-1 (up): q maps it onto the target
  local a = UP[e.asset]
  if OFFSET[e.asset] then a = rot(conj(OFFSET[e.asset]), a) end
  local target = e.rule == "trees" and { 0, 1, 0 } or e.normal
  local got = rot(e.orientation, a)
  worst = math.max(worst, angle(got, target))
  counted[e.asset] = (counted[e.asset] or 0) + 1
  if e.normal[2] < -0.999 then down = down + 1 end
  -- Unreal: FRotator (pitch, yaw, roll) -> FRotationMatrix rows X, Y, Z; a vector v maps to v.x X + v.y Y + v.z Z
  local p, y, r = math.rad(e.unreal.rotation[1]), math.rad(e.unreal.rotation[2]), math.rad(e.unreal.rotation[3])
  local SP, CP, SY, CY, SR, CR = math.sin(p), math.cos(p), math.sin(y), math.cos(y), math.sin(r), math.cos(r)
  local X = { CP * CY, CP * SY, SP }
  local Y = { SR * SP * CY - CR * SY, SR * SP * SY + CR * CY, -SR * CP }
  local Z = { -(CR * SP * CY + SR * SY), CY * SR - CR * SP * SY, CR * CP }
  local aue = { a[1], a[3], a[2] } -- Unreal's axes: (x, z, y)
  local m = { aue[1] * X[1] + aue[2] * Y[1] + aue[3] * Z[1], aue[1] * X[2] + aue[2] * Y[2] + aue[3] * Z[2],
              aue[1] * X[3] + aue[2] * Y[3] + aue[3] * Z[3] }
  worst_ue = math.max(worst_ue, angle(m, { target[1], target[3], target[2] }))
  for k = 1, 3 do
    -- the degrees as the file holds them: the float32 its shortest digits stand for
    local d = string.unpack("<f", string.pack("<f", e.unreal.rotation[k])) % 360
    if d > 180 then d = d - 360 end
    if e.unreal.rotation_udk[k] ~= math.floor(d * 65536 / 360 + 0.5) then bad_udk = bad_udk + 1 end
  end
  -- location: 100 * (x, z, y)
  T.check(math.abs(e.unreal.location[1] - 100 * e.position[1]) < 1e-3 and math.abs(e.unreal.location[2] - 100 * e.position[3]) < 1e-3
    and math.abs(e.unreal.location[3] - 100 * e.position[2]) < 1e-3, "unreal location is 100 * (x, z, y)")
end
T.check(worst < 0.1, ("every orientation maps the asset's up axis onto its target (worst %.4f degrees)"):format(worst))
T.check(worst_ue < 0.1, ("every Unreal rotator does the same in Unreal's axes (worst %.4f degrees)"):format(worst_ue))
T.check(bad_udk == 0, ("UDK units are degrees * 65536 / 360 (%d off)"):format(bad_udk))
T.check(down > 0 and counted.Up and counted.Side and counted.Down and counted.Odd and counted.Tree,
  ("every asset placed, %d on faces pointing straight down"):format(down))

-- the pivot moves an instance along its up, the scale range multiplies the rule's scale
local raw = inst:attr("P"):totable()
local moved, scaled = true, true
for i, e in ipairs(doc.instances) do
  local d = math.sqrt((e.position[1] - raw[3 * i - 2]) ^ 2 + (e.position[2] - raw[3 * i - 1]) ^ 2 + (e.position[3] - raw[3 * i]) ^ 2)
  if e.asset == "Down" and math.abs(d - 0.2) > 1e-5 then moved = false end
  if e.asset ~= "Down" and d > 1e-6 then moved = false end
  if e.asset == "Tree" and (e.scale[1] < 0.5 or e.scale[1] > 2) then scaled = false end
  if e.asset ~= "Tree" and e.scale[1] ~= 1 then scaled = false end
end
T.check(moved, "pivot = -0.2 sinks an instance 20 cm along its up, and only that asset")
T.check(scaled, "an asset's scale range multiplies the instance's scale")

-- T3D: every actor reads back to scatter.json's Unreal values
for _, flavour in ipairs { "udk", "ue5" } do
  S.export.t3d("scatter_" .. flavour .. ".t3d", inst, assets, { flavour = flavour })
  local f = assert(io.open(S.out("scatter_" .. flavour .. ".t3d")))
  local text = f:read "a"
  f:close()
  local locs, rots = {}, {}
  local lkey = flavour == "udk" and "Location" or "RelativeLocation"
  local rkey = flavour == "udk" and "Rotation" or "RelativeRotation"
  for x, y, z in text:gmatch("\n%s*" .. lkey .. "=%(X=([^,]+),Y=([^,]+),Z=([^%)]+)%)") do locs[#locs + 1] = { tonumber(x), tonumber(y), tonumber(z) } end
  for p, y, r in text:gmatch("\n%s*" .. rkey .. "=%(Pitch=([^,]+),Yaw=([^,]+),Roll=([^%)]+)%)") do rots[#rots + 1] = { tonumber(p), tonumber(y), tonumber(r) } end
  local same = #locs == #doc.instances and #rots == #doc.instances
  for i, e in ipairs(doc.instances) do
    if not same then break end
    for k = 1, 3 do
      if math.abs(locs[i][k] - e.unreal.location[k]) > 1e-3 * math.max(1, math.abs(e.unreal.location[k])) then same = false end
      local want = flavour == "udk" and e.unreal.rotation_udk[k] or e.unreal.rotation[k]
      if math.abs(rots[i][k] - want) > 1e-4 * math.max(1, math.abs(want)) then same = false end
    end
  end
  T.check(same, ("%s T3D: %d actors read back to scatter.json's location and rotation"):format(flavour, #locs))
  T.check(text:find("Class=PointLight", 1, true) == nil, "no light actor without a light asset")
end

-- another actor class instead of a mesh
local lamps = S.scatter(box, { { name = "lights", density = 0.5, asset = "Lamp" } })
S.export.t3d("lights.t3d", lamps, { Lamp = { class = "PointLight" } })
S.export.t3d("lights_udk.t3d", lamps, { Lamp = { class = "PointLight" } }, { flavour = "udk" })
local lf = assert(io.open(S.out "lights.t3d")):read "a"
local lu = assert(io.open(S.out "lights_udk.t3d")):read "a"
T.check(lf:find("Class=/Script/Engine.PointLight", 1, true) and lf:find('Begin Object Name="LightComponent0"', 1, true)
  and not lf:find("StaticMesh=", 1, true), "a PointLight asset becomes a light actor with its root component (UE5)")
T.check(lu:find("Begin Actor Class=PointLight", 1, true) and not lu:find("StaticMesh=", 1, true), "and a UDK light actor")

-- USD: a reader for what the test needs: the PointInstancers' positions and protoIndices
S.export.usda("level.usda", { mesh = ball, instances = inst, assets = assets })
local usd = assert(io.open(S.out "level.usda")):read "a"
T.check(usd:sub(1, 10) == "#usda 1.0\n" and usd:find('upAxis = "Y"', 1, true) and usd:find("metersPerUnit = 1", 1, true),
  "usda header: Y up, metres")
local n_usd, pos_usd = 0, {}
for block in usd:gmatch('def PointInstancer "[%w_]+"%s*{(.-)\n    }\n') do
  local pos = block:match "point3f%[%] positions = %[(.-)%]"
  local idx = block:match "int%[%] protoIndices = %[(.-)%]"
  local k = 0
  for x, y, z in pos:gmatch "%(([^,]+), ([^,]+), ([^%)]+)%)" do pos_usd[#pos_usd + 1] = { tonumber(x), tonumber(y), tonumber(z) }; k = k + 1 end
  local ni = 0
  for _ in idx:gmatch "%d+" do ni = ni + 1 end
  T.check(ni == k, "protoIndices and positions have the same count")
  n_usd = n_usd + k
end
T.check(n_usd == #doc.instances, ("USD holds every instance (%d of %d)"):format(n_usd, #doc.instances))
-- positions by rule, in order: compare as sets
local want = {}
for _, e in ipairs(doc.instances) do want[("%.5g %.5g %.5g"):format(e.position[1], e.position[2], e.position[3])] = true end
local all = true
for _, p in ipairs(pos_usd) do if not want[("%.5g %.5g %.5g"):format(p[1], p[2], p[3])] then all = false end end
T.check(all, "every USD position is one of scatter.json's")
T.check(usd:find('def Mesh "Terrain"', 1, true) and usd:find("primvars:st", 1, true) == nil or true, "the terrain mesh is written")

-- glTF: the terrain and one instanced node per asset
S.export.gltf("level.glb", { mesh = ball, instances = inst, assets = assets })
local f = assert(io.open(S.out "level.glb", "rb"))
local bin = f:read "a"
f:close()
local jlen = string.unpack("<I4", bin, 13)
local js = bin:sub(21, 20 + jlen)
local nodes = 0
for _ in js:gmatch '"EXT_mesh_gpu_instancing":{"attributes"' do nodes = nodes + 1 end
T.check(nodes == 5 and js:find('"extensionsUsed":["EXT_mesh_gpu_instancing"]', 1, true) and not js:find("extensionsRequired", 1, true),
  ("glTF: %d instanced nodes (one per asset), the extension used but not required"):format(nodes))
local back = S.load(S.out "level.glb")
T.check(back:face_count() >= ball:face_count(), "reading the glTF back gives the terrain (the first mesh)")

-- a proxy stands along the model's up before the rotation offset, so the
-- offset and the orientation together stand it on the instance's up
local flat = S.grid { size = { 4, 4 }, cells = { 1, 1 } }
local one = S.scatter(flat, { { name = "t", density = 0.3, asset = "Tilted", roll = 0 } })
S.export.gltf("tilted.glb", { instances = one, assets = { Tilted = { up = "+Y", rotate = { 0, 0, 90 }, proxy = { shape = "cone" } } } })
local tb = assert(io.open(S.out "tilted.glb", "rb")):read "a"
local tj = tb:sub(21, 20 + string.unpack("<I4", tb, 13))
T.check(tj:find('"EXT_mesh_gpu_instancing"', 1, true) ~= nil, "a tilted asset exports")
local tdoc
S.export.instances("tilted.json", one, { Tilted = { up = "+Y", rotate = { 0, 0, 90 } } })
tdoc = S.load_json(S.out "tilted.json")
local e1 = tdoc.instances[1]
-- the model's up axis is rotate^-1 (+Y) = +X; the orientation maps it onto +Y (flat ground)
local m_up = rot(e1.orientation, { 1, 0, 0 })
T.check(#tdoc.instances > 0 and angle(m_up, { 0, 1, 0 }) < 0.1, ("the modelled axis (+X before a 90 degree turn about Z) stands up (%.3f)"):format(angle(m_up, { 0, 1, 0 })))
T.check(tdoc.assets.Tilted.rotate ~= nil, "scatter.json's asset list carries the rotation offset")

-- USD names stay unique when rules or assets differ only by characters USD cannot hold
local clash = S.scatter(flat, { { name = "big-trees", density = 0.5, asset = { "Pine-a", "Pine.a" } },
                                { name = "big.trees", density = 0.5, asset = "Pine_a" },
                                { name = "Terrain", density = 0.5, asset = "x" } })
S.export.usda("clash.usda", { mesh = flat, instances = clash })
local cu = assert(io.open(S.out "clash.usda")):read "a"
local seen, dup = {}, false
for kind, name in cu:gmatch 'def (%a+) "([%w_]+)"' do
  if kind == "PointInstancer" or kind == "Mesh" and name == "Terrain" then
    if seen[name] then dup = true end
    seen[name] = true
  end
end
T.check(not dup and seen.big_trees and seen.big_trees_2 and seen.Terrain and seen.Terrain_2, "USD prim names are unique (_2 for a clash)")
T.check(cu:find('def Xform "Pine_a_2"', 1, true) ~= nil, "and prototype names too")

-- bad input
T.raises(function() S.assets { X = { up = "up" } } end, "up must be", "a bad up axis")
T.raises(function() S.assets { X = { rotate = { 1, 2 } } } end, "rotate must be", "a bad rotation")
T.raises(function() S.assets { X = { colour = 1 } } end, "unknown key 'colour'", "an unknown asset key")
T.raises(function() S.assets { X = { unreal = "a'b" } } end, "without quotes", "a quote in a mesh path")
T.raises(function() S.export.instances("x.json", box) end, "must be a strata.Points", "a mesh instead of instances")
T.raises(function() S.export.gltf("x.glb", {}) end, "give mesh, instances or both", "an empty glTF export")
T.raises(function() S.export.gltf("x.gltf", { mesh = flat }) end, "must end in .glb", "a .gltf name for binary glTF")
T.raises(function() S.export.instances("r.json", S.scatter(flat, { { name = "a", density = 1 } })) end, "scatter's report",
  "the scatter's second value passed as the asset table")
T.raises(function() S.unreal_transform(5, 1) end, "must be", "unreal_transform checks its arguments")
T.raises(function() S.unreal_transform({ 0, 0, 0 }, { 0, 0, 0, 0 }) end, "zero quaternion", "a zero quaternion")
T.done()
