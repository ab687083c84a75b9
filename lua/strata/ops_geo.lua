-- The geometry methods every mesh, point cloud and curve shares (counts,
-- attributes, bounds, hash, save) and the basic mesh operations (normals,
-- triangulate, edges, signed_volume, displace_noise, extrude, crop):
-- runtime/lua/l_geo.c. The cheap accessors are `raw`: the C function is called
-- directly (they run in per-point loops) and checks its own arguments.
local R = require "strata.registry"
local core = require "strata.core"

local CLASSES = { "point", "vertex", "face", "detail" }
local CLASS_DOC = "`\"point\"`, `\"vertex\"` (a face corner), `\"face\"` or `\"detail\"` (one value for the whole geometry)"

-- set's value: a strata.Array, or one number for every element
R.types.attr_value = function(_, v)
  if type(v) == "number" then
    if v ~= v or math.abs(v) > 1e30 then return nil, "must be a finite number or a strata.Array" end
    return v + 0.0
  end
  if core.typeof(v) == "Array" then return v end
  return nil, "must be a strata.Array or a number"
end
R.type_doc.attr_value = "Array|number"
R.lua_type.attr_value = "strata.Array|number"

-- crop's corners: two numbers {x, z} (no single number: a square around the
-- origin is rarely meant), so help reads "{x, z}" rather than vec2's "{x, y}"
local XZ = { no_scalar = true }
R.types.xz = function(_, v) return R.types.vec2(XZ, v) end
R.type_doc.xz = "{x, z}"
R.lua_type.xz = "number[]"

-- ---------------------------------------------------------------------------
-- cheap accessors (raw)
-- ---------------------------------------------------------------------------
local function count(name, what, example)
  R.op {
    kind = "Geometry", name = name, raw = true,
    summary = "The number of " .. what .. ".",
    returns = { { "integer", what } },
    example = example,
  }
end
count("point_count", "points (`#g` is the same)", 'for i = 1, g:point_count() do local x, y, z = g:point(i) end')
count("face_count", "faces (0 for points and curves)", 'S.log("%d faces", m:face_count())')
count("corner_count", "face corners (vertices): the length of a vertex attribute", 'local uv = S.array(m:corner_count(), 2)')

R.op {
  kind = "Geometry", name = "kind", raw = true,
  summary = 'The kind of the geometry: `"mesh"`, `"points"` or `"curve"`.',
  returns = { { "string", '"mesh", "points" or "curve"' } },
  example = 'if g:kind() == "curve" then S.log("a curve") end',
}

R.op {
  kind = "Geometry", name = "closed", raw = true,
  summary = "True for a closed curve (its last point joins its first); false otherwise.",
  returns = { { "boolean", "closed" } },
  example = 'local loop = c:closed()',
}

R.op {
  kind = "Geometry", name = "attr", raw = true,
  summary = "An attribute as a `strata.Array` (sharing storage until written), or nil.",
  doc = "Without a class the first found in the order point, vertex, face, detail is returned. Writing into the array copies it: the geometry is unchanged; `g:set` puts it back.",
  args = {
    { "name", "string", doc = "the attribute's name (`\"P\"`, `\"N\"`, `\"uv\"`, `\"group:walls\"`, a mask)" },
    { "class", "string", optional = true, choices = CLASSES, doc = "where to look: " .. CLASS_DOC .. "; any when absent" },
  },
  returns = { { "Array", "the attribute, or nil when the geometry has none of that name (and class)" } },
  example = 'local P = m:attr "P"',
}

R.op {
  kind = "Geometry", name = "has", raw = true,
  summary = "True when the geometry has an attribute of that name (and class).",
  args = {
    { "name", "string", doc = "the attribute's name" },
    { "class", "string", optional = true, choices = CLASSES, doc = "where to look: " .. CLASS_DOC .. "; any when absent" },
  },
  returns = { { "boolean", "present" } },
  example = 'if not m:has "N" then m = m:normals() end',
}

R.op {
  kind = "Geometry", name = "point", raw = true,
  summary = "The position of point i (1-based) as three numbers.",
  args = { { "i", "integer", min = 1, doc = "the point number, 1 to `g:point_count()`" } },
  returns = { { "number", "x" }, { "number", "y" }, { "number", "z" } },
  example = 'local x, y, z = g:point(1)',
}

R.op {
  kind = "Geometry", name = "face", raw = true,
  summary = "The 1-based point numbers of face i's corners, in order.",
  args = { { "i", "integer", min = 1, doc = "the face number, 1 to `m:face_count()`" } },
  returns = { { "table", "list of point numbers (3 or more)" } },
  example = 'local corners = m:face(1)',
}

-- ---------------------------------------------------------------------------
-- attributes, bounds, hash, save
-- ---------------------------------------------------------------------------
R.op {
  kind = "Geometry", name = "set",
  summary = "A copy with an attribute set from an array or one number.",
  doc = [[With an array and no class, the array's length picks the class: the
point count, then the face count, then the corner count, then 1 (detail); an
array whose length matches none is refused. With a class, the length must match
it. With a number, every element of the class (point when absent) gets it,
`components` times (1 when absent); `components` is for a number only (an array
has its own). Non-finite values are refused. The input is unchanged.]],
  args = {
    { "name", "string", doc = "the attribute's name (`\"P\"` replaces the positions)" },
    { "value", "attr_value", doc = "a `strata.Array` (one element per point, face, corner or 1) or a number for every element" },
    { "class", "string", optional = true, choices = CLASSES, doc = CLASS_DOC .. "; picked from the array's length (point for a number) when absent" },
    { "components", "integer", optional = true, min = 1, max = 4, doc = "components of a number value (1 when absent)" },
  },
  returns = { { "Geometry", "the copy with the attribute (same kind as the input)" } },
  example = 'local masked = m:set("mask", (m:attr "P"):component(2):remap(0, 50))',
}

R.op {
  kind = "Geometry", name = "remove",
  summary = "A copy without the attribute (in every class, or only in the one given).",
  doc = "`P` cannot be removed. Removing an attribute the geometry does not have is not an error. The input is unchanged.",
  args = {
    { "name", "string", doc = "the attribute's name" },
    { "class", "string", optional = true, choices = CLASSES, doc = CLASS_DOC .. "; every class when absent" },
  },
  returns = { { "Geometry", "the copy (same kind as the input)" } },
  example = 'local plain = m:remove "uv"',
}

R.op {
  kind = "Geometry", name = "attributes",
  summary = "The list of the geometry's attributes, in storage order.",
  returns = { { "table", "list of `{name, class, type = \"float\"|\"int\", components}`" } },
  example = 'for _, a in ipairs(m:attributes()) do S.log("%s %s", a.class, a.name) end',
}

R.op {
  kind = "Geometry", name = "bounds",
  summary = "The axis-aligned bounds of the points.",
  returns = { { "table", "{minx, miny, minz}" }, { "table", "{maxx, maxy, maxz}" } },
  example = 'local lo, hi = m:bounds()',
}

R.op {
  kind = "Geometry", name = "hash",
  summary = "A content hash (XXH64, 16 hex digits) of the geometry: kind, points, faces and every attribute.",
  doc = "Equal geometry hashes equal whatever its history. `S.hash(g)` also hashes the value's type, so it differs from `g:hash()`. A hash that cannot be computed (out of memory) raises an error: it never returns a value that could collide.",
  returns = { { "string", "16 hex digits" } },
  example = 'assert(a:hash() == b:hash())',
}

R.op {
  kind = "Geometry", name = "has_nonfinite",
  summary = "True when any float attribute holds NaN or Inf.",
  returns = { { "boolean", "some value is not finite" } },
  example = 'assert(not m:has_nonfinite())',
}

R.op {
  kind = "Geometry", name = "save",
  summary = "Writes the geometry to a file, the format chosen by the extension (`.glb`, `.obj`, `.ply`).",
  doc = [[The file is written to a temporary beside it and renamed into place;
geometry holding NaN or Inf is refused. Attributes the format cannot store are
listed in one warning (docs/formats.md). PLY is binary little endian unless
`ascii`. Use `S.out(name)` for a file in the run's output folder.

With `--preview` and no `S.preview` call, every mesh saved is rendered into
preview.png: the preview keeps its own reference to the saved geometry, so
closing or dropping the recipe's object afterwards does not affect it. Without
`--preview` nothing is kept.]],
  args = { { "path", "outpath", doc = "the file to write (as given; `.glb`, `.obj` or `.ply`)" } },
  options = {
    { "ascii", "boolean", false, doc = "write ASCII PLY instead of binary (`.ply` only)" },
  },
  returns = { { "Geometry", "the geometry itself" } },
  example = 'level:save(S.out "level.glb")',
}

-- ---------------------------------------------------------------------------
-- mesh operations
-- ---------------------------------------------------------------------------
R.op {
  kind = "Mesh", name = "normals",
  summary = "A copy with area-weighted point normals `N`.",
  returns = { { "Mesh", "the copy with point `N`" } },
  example = 'local shaded = m:normals()',
}

R.op {
  kind = "Mesh", name = "triangulate",
  summary = "A copy with only triangles (polygons fanned from their first corner); vertex and face attributes follow.",
  returns = { { "Mesh", "the triangulated copy" } },
  example = 'local tris = m:triangulate()',
}

R.op {
  kind = "Mesh", name = "edges",
  summary = "Counts the mesh's edges and its open, non-manifold and misoriented ones.",
  doc = "An open edge has one face, a non-manifold edge more than two; a misoriented edge is used twice in the same direction (neighbouring faces wound oppositely). `closed` is true when there are none of the three.",
  returns = { { "table", "`{edges, open, nonmanifold, misoriented, closed}`" } },
  example = 'assert(solid:edges().closed)',
}

R.op {
  kind = "Mesh", name = "signed_volume",
  summary = "The volume enclosed by a closed mesh: positive when its faces point outward.",
  returns = { { "number", "cubic metres (meaningless for an open mesh)" } },
  example = 'assert(rock:signed_volume() > 0)',
}

R.op {
  kind = "Mesh", name = "displace_noise",
  summary = "A copy with every point moved along +Y by `amplitude * noise(P) + offset` (a terrain height field).",
  doc = [[The noise is in [-1, 1] and a function of world position and seed only, so
neighbouring tiles match. `fbm` sums `octaves` layers of gradient noise, each
`lacunarity` times the frequency and `gain` times the amplitude of the one
before; `perlin` is one layer (`octaves`, `lacunarity` and `gain` are then
unused). Normals are recomputed. For noise along normals, masks and layers use
`m:displace`.]],
  options = {
    { "kind", "string", "fbm", choices = { "fbm", "perlin" }, doc = "`fbm` (fractal sum) or `perlin` (a single layer)" },
    { "amplitude", "number", 1, unit = "m", doc = "height of the noise (negative flips it)" },
    { "frequency", "vec3", 0.01, min = 0, unit = "1/m", doc = "features per metre, one number or {fx, fy, fz}" },
    { "octaves", "integer", 5, min = 1, max = 16, doc = "layers of `fbm`" },
    { "lacunarity", "number", 2, gt = 0, doc = "frequency factor from one octave to the next" },
    { "gain", "number", 0.5, gt = 0, doc = "amplitude factor from one octave to the next" },
    { "seed", "integer", 0, doc = "selects the noise pattern" },
    { "offset", "number", 0, unit = "m", doc = "added to every height after the noise" },
  },
  returns = { { "Mesh", "the displaced copy with point `N`" } },
  example = 'local ground = S.grid { size = { 200, 200 }, cells = { 200, 200 } }:displace_noise { amplitude = 8, frequency = 0.02, seed = 3 }',
}

R.op {
  kind = "Mesh", name = "extrude",
  summary = "A closed solid: the surface, walls along its boundary and a flat bottom `depth` metres below its lowest point (or a flat top above it).",
  doc = [[Made for height-field surfaces (a grid, a heightmap): the walls go straight
down from the open boundary. The faces get int face groups `group:top` (the
surface), `group:walls` and `group:bottom` (the flat cap). The solid is
consistently oriented outward, ready for `S.volume.from_mesh`.

`direction = "up"` builds the solid above the surface instead, its flat cap
`depth` metres above the highest point: the space over a path, which
`S.carve` intersects with a tunnel so the tunnel keeps the path as its floor.]],
  options = {
    { "depth", "number", 10, gt = 0, unit = "m", doc = "how far the bottom lies below the lowest point (0 is refused: the bottom would touch the surface); with `direction = \"up\"`, how far the cap lies above the highest point" },
    { "direction", "string", "down", choices = { "down", "up" }, doc = "down: the solid below the surface (a terrain); up: the solid above it" },
  },
  returns = { { "Mesh", "the closed solid" } },
  example = 'local solid = ground:extrude { depth = 20 }',
}

R.op {
  kind = "Mesh", name = "crop",
  summary = "A copy with the faces whose centroid lies inside an XZ rectangle (and the points they use).",
  doc = [[The rectangle includes its edges; attributes follow the faces and points kept.
No face inside gives an empty mesh. Build terrain a few metres larger than the
level and crop after meshing: the level's border is then plain ground, not the
rim where an extrusion's walls met the top.]],
  options = {
    { "min", "xz", required = true, unit = "m", doc = "the rectangle's lowest corner" },
    { "max", "xz", required = true, unit = "m", doc = "the rectangle's highest corner, above `min` on both axes" },
  },
  check = function(o)
    if not (o.min[1] < o.max[1] and o.min[2] < o.max[2]) then
      return string.format("the rectangle is empty: min {%g, %g} must be below max {%g, %g} on both axes",
        o.min[1], o.min[2], o.max[1], o.max[2])
    end
  end,
  returns = { { "Mesh", "the cropped copy" } },
  example = 'local level = terrain:crop { min = { -100, -100 }, max = { 100, 100 } }',
}
