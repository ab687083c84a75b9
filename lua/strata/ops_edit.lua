-- Editing geometry without point loops: transform, curve slices, face selection
-- and group masks (runtime/lua/l_edit.c, runtime/geo/edit.c).
local R = require "strata.registry"
local core = require "strata.core"

-- a face group name or a list of them, normalised to a plain list of strings
R.types.group_names = function(_, v)
  if type(v) == "string" then
    if v == "" then return nil, "must be a group name (not empty)" end
    return { v }
  end
  if type(v) ~= "table" or core.typeof(v) then return nil, "must be a group name or a list of names" end
  local out = {}
  for i = 1, #v do
    local s = v[i]
    if type(s) ~= "string" or s == "" then
      return nil, string.format("[%d] must be a group name (a non-empty string), got %s", i,
        type(s) == "string" and '""' or type(s) == "number" and tostring(s) or ("a " .. type(s)))
    end
    out[i] = s
  end
  if #out == 0 then return nil, "must be a group name or a non-empty list of names" end
  return out
end
R.type_doc.group_names = "string|{string...}"
R.lua_type.group_names = "string|string[]"

local ORDERS = { "srt", "str", "rst", "rts", "tsr", "trs" }

R.op {
  kind = "Geometry", name = "transform",
  summary = "A moved, rotated, scaled (or mirrored) copy of a mesh, point cloud or curve.",
  doc = [[Scales, rotates and translates every point about `pivot`, in the order
given by `order` (default `"srt"`: scale, then rotate, then translate, as
Houdini's Transform SOP). The rotation turns about X, then Y, then Z (Houdini's
default rotate order `xyz`), each right-handed: a positive angle turns
counter-clockwise seen from the positive end of the axis, so
`rotate = {0, 90, 0}` turns +X to -Z and +Z to +X. Multiples of 90 degrees are
exact. Every step happens about the pivot: `p' = M (p - pivot) + pivot`.

Computed in double precision and stored as float. Point `N` and vertex `N`
(float, 3 components) are transformed by the inverse transpose of the linear
part and renormalised, so they stay unit length and perpendicular to the
surface under non-uniform scales. A mirroring transform (an odd number of
negative scale factors) reverses every face's corner order (vertex attributes
follow their corners), so faces keep pointing outward and a closed mesh's
`signed_volume` stays positive (it scales by |sx sy sz|). Every other
attribute (uv, masks, groups, curve `width` and `tilt`) is unchanged. The
input is unchanged.]],
  options = {
    { "translate", "vec3", 0, unit = "m", doc = "offset {x, y, z} added after scale and rotation (with the default order)" },
    { "rotate", "vec3", 0, unit = "degrees", doc = "angles {x, y, z} about the X, then Y, then Z axis (right-handed)" },
    { "scale", "vec3", 1, doc = "factor: one number (uniform) or {x, y, z}; negative mirrors, 0 is refused" },
    { "pivot", "vec3", 0, unit = "m", doc = "the point scale and rotation happen about" },
    { "order", "string", "srt", choices = ORDERS,
      doc = "the order of scale (s), rotate (r) and translate (t): \"srt\" scales first and translates last" },
  },
  check = function(o)
    for k = 1, 3 do
      if o.scale[k] == 0 then
        return string.format("option 'scale'[%d] must not be 0 (it would flatten the geometry); use a small non-zero factor", k)
      end
    end
  end,
  returns = { { "Geometry", "the transformed copy (same kind as the input)" } },
  example = 'local rock2 = rock:transform { rotate = { 0, 45, 0 }, scale = { 2, 1, 2 }, translate = { 10, 0, 0 } }',
}

R.op {
  kind = "Curve", name = "slice",
  summary = "The part of a curve between two point numbers or two arc lengths, as an open curve.",
  doc = [[`by = "index"`: `from` and `to` are point numbers counted from 1, both
included; point attributes are copied. `by = "length"`: they are metres of arc
length from the first point (0 to `c:length()`); the two end points are
interpolated on their segments (float point attributes linearly, int ones from
the nearer point), and original points within a micrometre of an end are left
out so that no segment has zero length.

On an open curve `from` must come before `to`. On a closed curve `from > to`
goes through the seam (from the last point back to the first): `by = "index"`
with `from = 8, to = 2` on a 10-point loop gives points 8, 9, 10, 1, 2. The
result is always open and has at least 2 points; detail attributes are copied.
Values outside the curve are errors naming its point count or length.]],
  options = {
    { "from", "number", required = true, min = 0, doc = "where the slice starts: a point number (from 1) or metres along the curve" },
    { "to", "number", required = true, min = 0, doc = "where the slice ends (included): a point number or metres along the curve" },
    { "by", "string", "index", choices = { "index", "length" },
      doc = "index: from and to are point numbers; length: metres of arc length from the start" },
  },
  check = function(o)
    if o.by == "index" then
      for _, k in ipairs { "from", "to" } do
        if math.tointeger(o[k]) == nil then
          return string.format("option '%s' must be a whole point number when by = \"index\", got %.14g", k, o[k])
        end
      end
    end
  end,
  returns = { { "Curve", "the open slice" } },
  example = 'local first_half = path:slice { from = 0, to = path:length() / 2, by = "length" }',
}

local select_options = {
  { "group", "group_names", doc = "a face group name (the `group:NAME` face attributes: `top`, `walls` and `bottom` from extrude, `side` and `caps` from sweeps) or a list of names; a face in any of them matches" },
  { "where", "Array", doc = "a mask with one value per face (matches when > 0.5) or one per point (see `points`)" },
  { "points", "string", choices = { "all", "any" },
    doc = "reads `where` per point: a face matches when all or any of its points are > 0.5 (absent: per face when the mask has one value per face, else all)" },
}

local function select_check(o)
  if o.group == nil and o.where == nil then return "give group, where or both" end
  if o.points ~= nil and o.where == nil then return "option 'points' applies to a where mask; give where too" end
end

local select_rules = [[A face matches when it is in one of the `group`s (a nonzero `group:NAME`
face attribute, int or float) and, when `where` is given, the mask says so;
with both, a face must match both. The mask is an Array of single numbers:
with one value per face it is read per face (a face matches when its value is
> 0.5) unless `points` is given; with one value per point (a point attribute,
`m:group_mask(...)`, noise) it is read per point: a face matches when all of
its points (`points = "all"`, the default) or any of them (`points = "any"`)
are > 0.5. A mask with as many values as the mesh has both faces and points is
read per face unless `points` is given. Points no kept face uses are removed;
point, vertex, face and detail attributes follow what is kept, and kept
points keep their order. An unknown group is an error listing the mesh's
groups. Keeping no face gives an empty mesh.]]

R.op {
  kind = "Mesh", name = "select",
  summary = "Keeps the faces in a face group and/or where a mask is on, and the points they use.",
  doc = select_rules .. "\n\n`m:delete{...}` keeps the other faces.",
  options = select_options,
  check = select_check,
  returns = { { "Mesh", "the selected faces" } },
  example = 'local top = solid:select { group = "top" }',
}

R.op {
  kind = "Mesh", name = "delete",
  summary = "Removes the faces in a face group and/or where a mask is on, and the points left unused.",
  doc = "The faces `m:select{...}` with the same options would keep are removed; the others stay.\n\n" .. select_rules,
  options = select_options,
  check = select_check,
  returns = { { "Mesh", "the faces that remain" } },
  example = 'local open_box = box_with_groups:delete { group = "top" }\nlocal low = terrain:delete { where = terrain:attr("height_mask", "point"), points = "any" }',
}

R.op {
  kind = "Mesh", name = "group_mask",
  summary = "A point mask from a face group: 1 on points used by a face of the group, 0 elsewhere.",
  doc = [[A float Array with one value per point, for displacement masks and
`m:set`: points on the border of the group (used by faces in and out of it)
are 1. The group is the face attribute `group:NAME` (nonzero = in), as extrude
(`top`, `walls`, `bottom`) and sweeps (`side`, `caps`) make them. An unknown
group is an error listing the mesh's groups.]],
  args = { { "name", "string", doc = "the face group's name, without `group:`" } },
  returns = { { "Array", "the mask, one float per point" } },
  example = 'local top_mask = solid:group_mask("top")',
}
