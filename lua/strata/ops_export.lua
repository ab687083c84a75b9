-- Engine exports (report chapter 7; FORMATS.md; runtime/io/instances.c,
-- runtime/io/glb.c, runtime/lua/l_export.c): the asset table that says how
-- each asset sits on the surface and what it is in an engine, and the
-- writers that place the scattered instances in Unreal, glTF and USD.
local R = require "strata.registry"
local core = require "strata.core"

local function export_error(who, fmt, ...) core.error(who .. ": " .. string.format(fmt, ...)) end

local AXES = { ["+X"] = { 1, 0, 0 }, ["-X"] = { -1, 0, 0 }, ["+Y"] = { 0, 1, 0 }, ["-Y"] = { 0, -1, 0 },
               ["+Z"] = { 0, 0, 1 }, ["-Z"] = { 0, 0, -1 } }
local SHAPES = { cone = 0, sphere = 1, box = 2 }
local ASSET_KEYS = { up = true, rotate = true, quat = true, pivot = true, scale = true, unreal = true, udk = true,
                     file = true, proxy = true, class = true, root = true, align = true }
local ASSET_KEY_LIST = "up, rotate, quat, pivot, scale, unreal, udk, file, proxy, class, root, align"

local function finite(v) return type(v) == "number" and v == v and math.abs(v) ~= math.huge end

-- quaternion (x, y, z, w) of Euler degrees {x, y, z}: about X first, then Y, then Z (world axes)
local function euler_quat(e)
  local function axis(k, deg)
    local h = math.rad(deg) / 2
    local q = { 0, 0, 0, math.cos(h) }
    q[k] = math.sin(h)
    return q
  end
  local function mul(a, b)
    return { a[4] * b[1] + a[1] * b[4] + a[2] * b[3] - a[3] * b[2], a[4] * b[2] - a[1] * b[3] + a[2] * b[4] + a[3] * b[1],
             a[4] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[4], a[4] * b[4] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3] }
  end
  return mul(axis(3, e[3]), mul(axis(2, e[2]), axis(1, e[1])))
end

local srgb_hex = require("strata.ops_color").srgb_hex
local function srgb(who, v)
  if type(v) == "string" then
    return srgb_hex(v) or export_error(who, 'colour %q is not "#rrggbb"', v)
  end
  if type(v) == "table" and #v == 3 and finite(v[1]) and finite(v[2]) and finite(v[3]) then return { v[1], v[2], v[3] } end
  export_error(who, 'colour must be "#rrggbb" or linear {r, g, b}')
end

-- one checked asset entry
local function parse_asset(name, e)
  local who = "S.assets: " .. name
  if type(e) ~= "table" or core.typeof(e) then export_error(who, "an asset entry must be a table") end
  for k in pairs(e) do
    if not ASSET_KEYS[k] then export_error(who, "unknown key '%s' (known: %s)", tostring(k), ASSET_KEY_LIST) end
  end
  local a = { name = name }
  local up = e.up or "+Y"
  if type(up) == "string" then
    if not AXES[up] then export_error(who, 'up must be "+X", "-X", "+Y", "-Y", "+Z", "-Z" or {x, y, z}, got %q', up) end
    a.up, a.up_label = AXES[up], up
  elseif type(up) == "table" and #up == 3 and finite(up[1]) and finite(up[2]) and finite(up[3]) then
    local l = math.sqrt(up[1] ^ 2 + up[2] ^ 2 + up[3] ^ 2)
    if l < 1e-9 then export_error(who, "up must not be the zero vector") end
    a.up = { up[1] / l, up[2] / l, up[3] / l }
    a.up_label = ("%.6g %.6g %.6g"):format(a.up[1], a.up[2], a.up[3])
  else
    export_error(who, 'up must be "+X", "-X", "+Y", "-Y", "+Z", "-Z" or {x, y, z}')
  end
  if e.rotate ~= nil and e.quat ~= nil then export_error(who, "give rotate (Euler degrees) or quat, not both") end
  if e.rotate ~= nil then
    local r = e.rotate
    if type(r) ~= "table" or #r ~= 3 or not (finite(r[1]) and finite(r[2]) and finite(r[3])) then
      export_error(who, "rotate must be {x, y, z} Euler degrees")
    end
    a.offset = euler_quat(r)
  elseif e.quat ~= nil then
    local q = e.quat
    if type(q) ~= "table" or #q ~= 4 or not (finite(q[1]) and finite(q[2]) and finite(q[3]) and finite(q[4])) then
      export_error(who, "quat must be {x, y, z, w}")
    end
    local l = math.sqrt(q[1] ^ 2 + q[2] ^ 2 + q[3] ^ 2 + q[4] ^ 2)
    if l < 1e-9 then export_error(who, "quat must not be zero") end
    a.offset = { q[1] / l, q[2] / l, q[3] / l, q[4] / l }
  else
    a.offset = { 0, 0, 0, 1 }
  end
  a.pivot = e.pivot or 0
  if not finite(a.pivot) then export_error(who, "pivot must be a number of metres along the up axis") end
  local sc = e.scale or { 1, 1 }
  if type(sc) == "number" then sc = { sc, sc } end
  if type(sc) ~= "table" or #sc ~= 2 or not (finite(sc[1]) and finite(sc[2])) or sc[1] <= 0 or sc[2] <= 0 then
    export_error(who, "scale must be a number or {min, max} > 0")
  end
  a.scale_min, a.scale_max = math.min(sc[1], sc[2]), math.max(sc[1], sc[2])
  for _, k in ipairs { "unreal", "udk", "class", "root", "align", "file" } do
    if e[k] ~= nil and (type(e[k]) ~= "string" or e[k] == "" or e[k]:find "[%c'\"]") then
      export_error(who, "%s must be a non-empty string without quotes or control characters", k)
    end
    a[k] = e[k]
  end
  local px = e.proxy or {}
  if type(px) ~= "table" then export_error(who, "proxy must be {shape, size = {w, h}, colour}") end
  for k in pairs(px) do
    if k ~= "shape" and k ~= "size" and k ~= "colour" then export_error(who, "proxy: unknown key '%s' (known: shape, size, colour)", tostring(k)) end
  end
  a.proxy_shape = SHAPES[px.shape or "cone"]
  if a.proxy_shape == nil then export_error(who, 'proxy shape must be "cone", "sphere" or "box"') end
  local size = px.size or { 1, 2 }
  if type(size) == "number" then size = { size, size } end
  if type(size) ~= "table" or not (finite(size[1]) and finite(size[2])) or size[1] <= 0 or size[2] <= 0
      or (size[3] ~= nil and not (finite(size[3]) and size[3] > 0)) then
    export_error(who, "proxy size must be {width, height[, depth]} > 0")
  end
  a.proxy_size = size
  a.proxy_colour = srgb(who, px.colour or "#6b8e4e")
  return a
end

local ASSETS_MT = { __name = "strata.assets" }
ASSETS_MT.__index = ASSETS_MT

R.op {
  kind = "S", name = "assets",
  summary = "The asset table: per asset its up axis, rotation offset, pivot, scale range, Unreal paths, mesh file or proxy, or an actor class.",
  doc = [[One entry per asset name (the names the scatter rules give):

- `up`: which axis of the asset's own space is its up (`"+Y"` for trees as
  most tools model them, `"+Z"` for props modelled Z-up, any signed axis or a
  vector). The instance's `up` (the surface normal, world +Y or a blend, as
  the rule's `align` said) is where that axis ends up.
- `rotate = {x, y, z}` (Euler degrees, about X, then Y, then Z) or `quat`: a
  rotation applied to the asset before anything else, to fix how it was
  modelled; `up` names the axis after it. Orientation =
  `q_align(up -> instance up) * q_roll(up, roll) * rotate` (FORMATS.md).
- `pivot`: metres along the instance's up (`-0.2` sinks a rock 20 cm).
- `scale = {min, max}`: multiplies the instance's scale by a value drawn per
  instance (keyed by its position, so a tile gets the same value).
- `unreal` (`"/Game/Trees/SM_Pine.SM_Pine"`) and `udk` (`"Trees.Pine.SM_Pine"`):
  the mesh references of the T3D files (defaults `/Game/strata/<name>.<name>`
  and `strata.<name>`).
- `file`: a `.glb`, `.obj` or `.ply` of the asset (relative to the recipe) for
  glTF and USD; otherwise `proxy = {shape = "cone" | "sphere" | "box", size =
  {w, h[, d]}, colour = "#rrggbb"}` stands in (a cone 1 x 2 m by default; `d`
  is a box's or a sphere's depth along z).
- `class`: place another actor class instead of a static mesh (`"PointLight"`,
  `"PlayerStart"`, `"Note"`, a Blueprint `"/Game/BP_Spawn.BP_Spawn_C"`), with
  `root` its root component's name for UE4/5 when it is not the usual one
  (`LightComponent0` for lights, `CollisionCapsule` for a player start,
  `DefaultSceneRoot` otherwise): the report's weapons, lights, path nodes and
  spawn points, placed by the same rules.
- `align`: a note for scatter.json's asset list ("world", "normal").]],
  args = { { "entries", "table", doc = "{name = {up, rotate | quat, pivot, scale, unreal, udk, file | proxy, class, root, align}}" } },
  returns = { { "table", "the checked asset table (pass it to the S.export functions)" } },
  example = 'local assets = S.assets { Pine = { up = "+Y", unreal = "/Game/Trees/SM_Pine.SM_Pine", proxy = { shape = "cone", size = { 3, 9 } } } }',
  lua = function(entries)
    if getmetatable(entries) == ASSETS_MT then return entries end
    local names = {}
    for k in pairs(entries) do
      if type(k) ~= "string" or k == "" then export_error("S.assets", "asset names must be non-empty strings, got %s", tostring(k)) end
      names[#names + 1] = k
    end
    table.sort(names)
    local t = setmetatable({ entries = {}, names = names }, ASSETS_MT)
    for _, n in ipairs(names) do t.entries[n] = parse_asset(n, entries[n]) end
    return t
  end,
}

-- the asset table as the C side wants it: one entry per asset of the points, in their index order
-- asset meshes (a file read, a proxy built) once per asset table
local mesh_cache = setmetatable({}, { __mode = "k" })
local function asset_list(who, points, assets, want_mesh)
  if type(assets) == "table" and assets.order and assets.rules and assets.placed then
    -- S.export.instances(path, S.scatter(...)): Lua passed the scatter's report along
    export_error(who, "the assets argument is a scatter's report (S.scatter returns two values: wrap the call in parentheses, or pass the asset table)")
  end
  if assets ~= nil and getmetatable(assets) ~= ASSETS_MT then assets = require("strata").assets(assets) end
  local names = points:assets()
  if #names == 0 then export_error(who, "the points have no asset names (make them with S.scatter or curve:place)") end
  local out = {}
  for i, n in ipairs(names) do
    local a = assets and assets.entries[n]
    if not a then
      if assets then core.warn(("%s: asset '%s' is not in the asset table; using the defaults (+Y up, a cone proxy)"):format(who, n)) end
      a = parse_asset(n, {})
    end
    local e = {}
    for k, v in pairs(a) do e[k] = v end
    e.unreal = e.unreal or ("/Game/strata/%s.%s"):format(n, n)
    e.udk = e.udk or ("strata.%s"):format(n)
    if want_mesh then
      local cache = assets and (mesh_cache[assets] or {}) or {}
      if assets then mesh_cache[assets] = cache end
      local m = cache[n]
      if not m then
        if a.file then
          local ok, g = pcall(require("strata").load, a.file)
          if not ok then export_error(who, "asset '%s': %s", n, tostring(g)) end
          if core.typeof(g) ~= "Mesh" then export_error(who, "asset '%s': %s holds no mesh", n, a.file) end
          m = g
        else
          -- the proxy stands in for the model before its rotation offset: along
          -- offset^-1 (up), so that the orientation (which applies the offset
          -- first) stands it on the instance's up
          local q, v = a.offset, a.up
          local x, y, z, w = -q[1], -q[2], -q[3], q[4]
          local tx, ty, tz = 2 * (y * v[3] - z * v[2]), 2 * (z * v[1] - x * v[3]), 2 * (x * v[2] - y * v[1])
          local axis = { v[1] + w * tx + (y * tz - z * ty), v[2] + w * ty + (z * tx - x * tz), v[3] + w * tz + (x * ty - y * tx) }
          m = core._proxy_mesh(a.proxy_shape, a.proxy_size[1], a.proxy_size[2], a.proxy_colour, axis, a.proxy_size[3] or 0)
        end
        cache[n] = m
      end
      e.mesh = m
    end
    out[i] = e
  end
  return out
end

local function check_points(who, p)
  if core.typeof(p) ~= "Points" then export_error(who, "the instances must be a strata.Points (from S.scatter or curve:place)") end
  for _, a in ipairs { "up", "roll", "asset", "rule", "id", "N" } do
    if not p:has(a) then export_error(who, "the instances have no '%s' attribute (make them with S.scatter or curve:place)", a) end
  end
end

local seed_opt = { "seed", "integer", 0, min = 0, doc = "the seed of the asset scale ranges" }
-- what a scene export (glTF, USD) takes: the terrain, the instances, their assets
local scene_options = {
  { "mesh", "Mesh", doc = "the terrain" },
  { "instances", "Points", doc = "the instances" },
  { "assets", "any", doc = "the asset table (S.assets or its entries)" },
  seed_opt,
}

R.op {
  kind = "S.export", name = "instances",
  summary = "Writes scatter.json: every instance with its position, normal, orientation, scale, asset, rule and Unreal transform (FORMATS.md).",
  doc = [[The engine-neutral record of every placed asset, and the source the
other formats agree with. Per instance: `id`, `rule`, `asset`, `position`,
`normal`, `orientation` (x, y, z, w: asset space to world, with the asset's
up axis and rotation offset), `scale` ([s, s, s]), and `unreal` with
`location` (centimetres, Unreal's axes: 100 * (x, z, y)), `rotation`
(pitch, yaw, roll degrees from FQuat::Rotator) and `rotation_udk` (65536ths
of a turn, signed). The asset list gives each asset's up axis and mesh paths.
Floats keep the digits that read back to the same float32.]],
  args = {
    { "path", "outpath", doc = "the file (relative: in the run's output folder)" },
    { "points", "Points", doc = "the instances" },
    { "assets", "any", optional = true, doc = "the asset table (S.assets or its entries); missing assets get the defaults" },
  },
  options = { seed_opt },
  returns = { { "integer", "instances written" } },
  example = 'S.export.instances("scatter.json", inst, assets)',
  lua = function(path, points, assets, o)
    check_points("S.export.instances", points)
    return core._export_instances(path, points, asset_list("S.export.instances", points, assets), points:rules(), o.seed, "json")
  end,
}

R.op {
  kind = "S.export", name = "t3d",
  summary = "Writes Unreal T3D actors to paste into the editor: UDK (integer rotators) or UE4/UE5 (degrees, folders per rule).",
  doc = [[One actor per instance, converted to Unreal's axes and centimetres
(FORMATS.md): a StaticMeshActor with the asset's `udk` / `unreal` mesh, or
the asset's `class`. `flavour = "udk"`: UE3 syntax, `Rotation` in 65536ths of
a turn (signed), the rule as the actor's `Tag`; `"ue5"`: UE4/5 syntax,
`RelativeRotation` in degrees, `FolderPath="strata/<rule>"`, `ActorLabel`.
Select all in a text editor, copy, and paste into the level viewport.]],
  args = {
    { "path", "outpath", doc = "the .t3d file (relative: in the run's output folder)" },
    { "points", "Points", doc = "the instances" },
    { "assets", "any", optional = true, doc = "the asset table (S.assets or its entries)" },
  },
  options = { { "flavour", "string", "ue5", choices = { "udk", "ue5" }, doc = "UDK / UE3 or UE4 / UE5 syntax" }, seed_opt },
  returns = { { "integer", "actors written" } },
  example = 'S.export.t3d("scatter_ue5.t3d", inst, assets, { flavour = "ue5" })',
  lua = function(path, points, assets, o)
    check_points("S.export.t3d", points)
    return core._export_instances(path, points, asset_list("S.export.t3d", points, assets), points:rules(), o.seed,
                                  o.flavour == "udk" and "t3d_udk" or "t3d_ue5")
  end,
}

R.op {
  kind = "S.export", name = "gltf",
  summary = "Writes one .glb with the terrain and every asset instanced on its own node (EXT_mesh_gpu_instancing).",
  doc = [[The terrain with its normals, UVs, `COLOR_0` and mask channels (as
`mesh:save` writes it), then one node per asset that has instances: the
asset's `file` (or its proxy) as a mesh, drawn once per instance by
EXT_mesh_gpu_instancing (TRANSLATION, ROTATION, SCALE). The extension is
listed as used, not required, so viewers without it still open the file.
three.js and Babylon.js draw the instances; Blender 4 imports them as objects
sharing a mesh.]],
  args = { { "path", "outpath", doc = "the .glb file (relative: in the run's output folder)" } },
  options = scene_options,
  returns = {},
  example = 'S.export.gltf("level.glb", { mesh = terrain, instances = inst, assets = assets })',
  lua = function(path, o)
    local who = "S.export.gltf"
    if not o.mesh and not o.instances then export_error(who, "give mesh, instances or both") end
    local list
    if o.instances then check_points(who, o.instances); list = asset_list(who, o.instances, o.assets, true) end
    core._export_gltf(path, o.mesh, o.instances, list, o.seed)
  end,
}

R.op {
  kind = "S.export", name = "usda",
  summary = "Writes a USD stage (.usda): the terrain as a Mesh, the instances as one PointInstancer per rule.",
  doc = [[`upAxis = "Y"`, `metersPerUnit = 1`, default prim `/World`. The
terrain is `/World/Terrain` with `points`, `normals`,
`primvars:displayColor` (from `Cd`) and `primvars:st` (from `uv`:
face-varying where the UVs are split at seams). Each rule becomes
`/World/<rule>`, a PointInstancer whose prototypes are its assets
(`Protos/<asset>`, the asset's file or proxy), with `protoIndices`,
`positions`, `orientations` (quath, written w, x, y, z) and `scales`. Names
that are not USD identifiers get '_' for the other characters.]],
  args = { { "path", "outpath", doc = "the .usda file (relative: in the run's output folder)" } },
  options = scene_options,
  returns = {},
  example = 'S.export.usda("level.usda", { mesh = terrain, instances = inst, assets = assets })',
  lua = function(path, o)
    local who = "S.export.usda"
    if not o.mesh and not o.instances then export_error(who, "give mesh, instances or both") end
    local list, rules
    if o.instances then
      check_points(who, o.instances)
      list, rules = asset_list(who, o.instances, o.assets, true), o.instances:rules()
    end
    core._export_usda(path, o.mesh, o.instances, list, rules, o.seed)
  end,
}

R.op {
  kind = "S", name = "unreal_transform",
  summary = "Unreal's location (cm), rotator (degrees) and UDK rotator of a position and orientation, as the exports write them.",
  args = { { "position", "vec3", no_scalar = true, doc = "{x, y, z} metres" },
           { "orientation", "vec4", no_scalar = true, doc = "{x, y, z, w}, a unit quaternion (it is normalised)" } },
  returns = { { "table", "location {X, Y, Z}" }, { "table", "rotation {pitch, yaw, roll}" }, { "table", "UDK units {pitch, yaw, roll}" } },
  example = "local loc, rot, udk = S.unreal_transform({ 1, 2, 3 }, { 0, 0, 0, 1 })",
  lua = function(p, q)
    local l = math.sqrt(q[1] ^ 2 + q[2] ^ 2 + q[3] ^ 2 + q[4] ^ 2)
    if l < 1e-12 then export_error("S.unreal_transform", "the orientation must not be the zero quaternion") end
    return core._unreal(p[1], p[2], p[3], q[1] / l, q[2] / l, q[3] / l, q[4] / l)
  end,
}
