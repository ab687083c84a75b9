-- Volumes: OpenVDB narrow-band level sets (runtime/lua/l_volume.c,
-- runtime/bridge/vdb.cpp and vdb_ops.cpp). Volumes are values: every
-- operation returns a new volume and leaves its inputs unchanged.
local R = require "strata.registry"

-- from_mesh and estimate take the same options, so an estimate is made for
-- exactly the volume from_mesh would build
local function volume_options()
  return {
    { "voxel", "number", required = true, gt = 0, unit = "m",
      doc = "the voxel size: the volume's resolution (smaller is finer and costs about 1/voxel² more memory)" },
    { "band", "number", 3, min = 1, max = 1000, unit = "voxels",
      doc = "half-width of the narrow band around the surface; widen it to bridge wider gaps with `fill = \"winding\"`" },
    { "fill", "string", "closed", choices = { "closed", "winding", "shell" },
      doc = "how the inside is found: `closed` (a closed mesh), `winding` (generalised winding number, for meshes with "
        .. "holes and cracks) or `shell` (a solid of `thickness` around a sheet)" },
    { "thickness", "number", nil, gt = 0, unit = "m",
      doc = "`fill = \"shell\"` only: full thickness of the solid around the surface (default two voxels)" },
  }
end

local function thickness_needs_shell(o)
  if o.thickness ~= nil and o.fill ~= "shell" then
    return string.format("option 'thickness' applies only to fill = \"shell\" (fill is \"%s\")", o.fill)
  end
end

R.op {
  kind = "S.volume", name = "from_mesh",
  summary = "A narrow-band signed distance level set (OpenVDB) of a mesh: the solid to carve and add to.",
  doc = [[The volume's inside is negative, its outside positive; `v:to_mesh{}` makes a
closed surface of it again. `fill` says how the inside is found. `"closed"`
(default) needs a closed mesh and refuses an open one, naming an open edge
(points numbered from 1). `"winding"` signs by the generalised winding number
(inside where |w| > 1/2), for meshes with holes, cracks or overlapping pieces;
gaps up to about the band's width are closed with a smooth membrane, and a
warning says when the mesh looks like an open sheet (it has no inside to find:
extrude a terrain instead). `"shell"` makes the solid of every point within
`thickness / 2` of the surface (default thickness two voxels), for sheets such
as a cliff card or an unextruded terrain.

Refuses meshes without faces or of zero area, voxel sizes larger than the mesh,
results with no voxel inside, and volumes whose estimate (`S.volume.estimate`)
exceeds the memory cap before building: the message gives the estimate and a
voxel size that fits.]],
  args = { { "mesh", "Mesh", doc = "the mesh to voxelise" } },
  options = volume_options(),
  check = thickness_needs_shell,
  returns = { { "Volume", "the level set" } },
  example = 'local v = S.volume.from_mesh(solid, { voxel = 0.5 })',
}

R.op {
  kind = "S.volume", name = "from_heightfield",
  summary = "The level set of the solid under a terrain grid, straight from the grid: what `from_mesh(ground:extrude{...})` gives, several times faster and in a fraction of the memory.",
  doc = [[`ground` must be a triangle grid in XZ as `S.grid` makes it, moved only in
Y (`displace_noise`, `S.stamp`); the lattice and each cell's diagonal are read
from the mesh, and anything else is refused, naming the point, face or cell
("the ground is not a regular XZ grid (point N ...)"). The solid is every
point over the rectangle `min`..`max` (default the whole grid; any
rectangle, clipped to the grid) between `bottom` and the ground:
`bottom` is an absolute y, or `depth` metres below the lowest ground inside
the rectangle (default 20 m); give one of them, not both.

The result is the kind of grid `from_mesh` makes of the extruded surface
(same voxel positions, band, background, inside negative, the inside below the
band filled), so CSG with other volumes and `to_mesh` work as usual. Around
the ground the values are the exact distance to the grid's triangles (OpenVDB's
own closest-triangle distances to 1e-6 voxel; `from_mesh`'s last smoothing pass
moves its values near the surface by a few hundredths of a voxel, up to half a
voxel at sharp creases, so the two meshes agree to about 0.005 voxel on
average); around the walls and bottom the exact distance to the box under the
rectangle; near the rim where the ground meets a wall of a rectangle smaller
than the grid, the larger of the two (a lower bound of the distance). Same
result for any thread count; refuses, with the estimate, volumes over the
memory cap before building.]],
  args = { { "ground", "Mesh", doc = "the terrain grid (S.grid moved in Y, e.g. stamped)" } },
  options = {
    { "voxel", "number", required = true, gt = 0, unit = "m",
      doc = "the voxel size: the volume's resolution" },
    { "band", "number", 3, min = 1, max = 1000, unit = "voxels", doc = "half-width of the narrow band around the surface" },
    { "depth", "number", nil, gt = 0, unit = "m",
      doc = "how far the bottom lies below the lowest ground inside the rectangle (default 20; not with `bottom`)" },
    { "bottom", "number", nil, unit = "m", doc = "the bottom's absolute y, below the lowest ground (not with `depth`)" },
    { "min", "xz", nil, unit = "m", doc = "the rectangle's lowest corner {x, z} (default the grid's)" },
    { "max", "xz", nil, unit = "m", doc = "the rectangle's highest corner {x, z}, above `min` on both axes (default the grid's)" },
  },
  check = function(o)
    if o.depth ~= nil and o.bottom ~= nil then
      return "give option 'depth' (metres below the lowest ground) or 'bottom' (an absolute y), not both"
    end
    if o.min and o.max and not (o.min[1] < o.max[1] and o.min[2] < o.max[2]) then
      return string.format("the rectangle is empty: min {%g, %g} must be below max {%g, %g} on both axes",
        o.min[1], o.min[2], o.max[1], o.max[2])
    end
  end,
  returns = { { "Volume", "the level set of the solid" } },
  example = 'local v = S.volume.from_heightfield(ground, { voxel = 0.5, depth = 40 }):subtract(tunnel)',
}

R.op {
  kind = "S.volume", name = "estimate",
  summary = "What `S.volume.from_mesh` would build, estimated without building: active voxels and bytes.",
  doc = [[Takes the options of `S.volume.from_mesh` and returns one table: `voxels`,
the estimated active voxels (an upper bound), and `bytes`, the estimated memory
while building (what the memory cap is checked against); with them `voxel`,
`band` and `fill`, the options the estimate was made for (defaults filled in),
and with `fill = "shell"` also `thickness`, the shell's full thickness in
metres (two voxels when not given).

The counts are whole numbers: integers up to 2^53; a larger estimate (a voxel
size far too small for the mesh) is a float, never a wrapped or negative
integer. Refuses what `from_mesh` refuses before building (no faces, zero area,
bad voxel size).]],
  args = { { "mesh", "Mesh", doc = "the mesh from_mesh would voxelise" } },
  options = volume_options(),
  check = thickness_needs_shell,
  returns = { { "table", "{voxels, bytes, voxel, band, fill, thickness}: the estimate and what it was made for" } },
  example = 'local est = S.volume.estimate(solid, { voxel = 0.25 }); S.log("%d voxels, %.0f MiB", est.voxels, est.bytes / 2^20)',
}

R.op {
  kind = "S.volume", name = "load",
  summary = "Reads a level set from a `.vdb` file.",
  doc = [[Reads the file's first float grid as a
level set; its voxels must be uniform. A relative path is the recipe's
folder's; errors name the path tried.]],
  args = { { "path", "path", doc = "the `.vdb` file (relative paths resolve against the recipe's folder)" } },
  returns = { { "Volume", "the level set" } },
  example = 'local rock = S.volume.load "rock.vdb"',
}

R.op {
  kind = "Volume", name = "to_mesh",
  summary = "A closed triangle mesh of the volume's iso-surface.",
  doc = [[Quads are split into triangles deterministically. `resolution = k` meshes at
k times the voxel density (the level set is rebuilt at voxel / k first: about
k² the triangles). `adaptivity` merges flat cells into larger polygons
(OpenVDB's adaptive mesher); `detail = {volumes}` keeps every voxel within
`detail_distance` of those volumes' surfaces, so a tunnel or an arch keeps its
shape while the flat ground around it is merged. Refuses, with the estimate, a surface over the memory cap.]],
  options = {
    { "resolution", "number", 1, min = 0.125, max = 16,
      doc = "mesh at this many times the voxel density (1: as the volume is)" },
    { "offset", "number", 0, unit = "m",
      doc = "the iso-surface's distance from the surface (> 0 outside); must lie inside the narrow band" },
    { "adaptivity", "number", 0, min = 0, max = 1,
      doc = "0 keeps every triangle; towards 1 merges flat regions into fewer, larger triangles" },
    { "detail", "list", doc = "volumes (on this volume's voxel grid) near whose surfaces every voxel is meshed despite `adaptivity`: the features that must keep their shape" },
    { "detail_distance", "number", 0, min = 0, unit = "m",
      doc = "how far from the `detail` volumes' surfaces full detail reaches (0: their narrow bands)" },
  },
  returns = { { "Mesh", "a closed triangle mesh" } },
  example = 'local surface = v:to_mesh {}',
}

local csg_doc = [[In the recipe's order (`v` minus `w` for subtract). `smooth = 0` is
OpenVDB's exact boolean; `smooth = r` metres blends with a polynomial smooth
minimum of radius r (a fillet on union, rounded rims on subtract). Inputs whose
band is too narrow for r are widened automatically (fast sweeping), and a note
says so ("smooth radius 2 m needs a band of N voxels; widened from 3"). When
the two volumes overlap in a small part of the larger one (an arch on a
terrain), only that part is widened, blended and re-normalised, and the rest is
the exact boolean, whose band is the narrower input's; otherwise the whole
blended result is re-normalised to a signed distance with the wider input's
band. Both volumes must have the same voxel size. Refuses, with the estimate, a
result over the memory cap. Same result for any thread count.]]

local function csg(name, summary, example)
  R.op {
    kind = "Volume", name = name, summary = summary, doc = csg_doc,
    args = { { "other", "Volume", doc = "the second volume (same voxel size)" } },
    options = {
      { "smooth", "number", 0, min = 0, unit = "m", doc = "blend radius (0: the exact boolean)" },
    },
    returns = { { "Volume", "a new volume" } },
    example = example,
  }
end
csg("union", "The solid of either volume (a smooth blend with `smooth`).",
  'v = v:union(arch, { smooth = 2 })')
csg("subtract", "This volume minus the other (rounded rims with `smooth`).",
  'v = v:subtract(tunnel)')
csg("intersect", "The solid common to both volumes.",
  'local core = v:intersect(slab)')

R.op {
  kind = "Volume", name = "offset",
  summary = "Grows (> 0) or shrinks (< 0) the solid by a distance along the surface normal.",
  doc = [[OpenVDB's level set offset (steps of half a voxel, re-normalised after each);
at most 20000 voxels per call. A bare number is the distance: `v:offset(0.5)`
is `v:offset{distance = 0.5}`.]],
  options = {
    { "distance", "number", required = true, unit = "m", doc = "how far the surface moves (> 0 grows, < 0 shrinks)" },
  },
  shorthand = "distance",
  returns = { { "Volume", "a new volume" } },
  example = 'local grown = v:offset(0.5)',
}

R.op {
  kind = "Volume", name = "smooth",
  summary = "Smooths the solid's surface: mean-curvature flow or a Gaussian filter of the distance field.",
  doc = [[`"mean"` (mean-curvature flow) removes bumps and keeps flat areas; `"gaussian"`
filters the distance field with a kernel of half-width `width` voxels (at most
the band's half-width).]],
  options = {
    { "method", "string", "mean", choices = { "mean", "gaussian" },
      doc = "mean (mean-curvature flow) or gaussian (a filter of the distance field)" },
    { "iterations", "integer", 1, min = 1, max = 1000, doc = "filter passes" },
    { "width", "integer", 1, min = 1, unit = "voxels", doc = "gaussian only: kernel half-width, at most the band" },
  },
  returns = { { "Volume", "a new volume" } },
  example = 'local soft = v:smooth { method = "gaussian", iterations = 2 }',
}

R.op {
  kind = "Volume", name = "noise",
  summary = "fBm noise added to the signed distance before meshing: true 3D rock shapes with overhangs.",
  doc = [[Unlike `displace_noise` after meshing, the surface may fold over itself. Keyed
by world position, so tiles with one seed agree where they meet. The surface
moves by up to `amplitude`, so the band is widened by amplitude / voxel first,
with a note when the amplitude is more than the band ("amplitude 1 m needs a
band of N voxels; widened from 3"). The result is re-normalised to a signed
distance with the input's band. `amplitude = 0` returns the input unchanged
(same hash). Same result for any thread count.]],
  options = {
    { "amplitude", "number", required = true, unit = "m", doc = "how far the surface moves at most (either sign)" },
    { "frequency", "vec3", 0.1, min = 0, unit = "cycles/m", doc = "noise frequency, per axis {fx, fy, fz} or one number" },
    { "octaves", "integer", 5, min = 1, max = 16, doc = "fBm octaves" },
    { "lacunarity", "number", 2, gt = 0, doc = "frequency factor from one octave to the next" },
    { "gain", "number", 0.5, gt = 0, doc = "amplitude factor from one octave to the next" },
    { "seed", "integer", 0, doc = "noise seed (any whole number)" },
  },
  returns = { { "Volume", "a new volume" } },
  example = 'local rock = ball:noise { amplitude = 0.3, frequency = 1.5, seed = 7 }',
}

local function property(name, summary, ret, example)
  R.op { kind = "Volume", name = name, summary = summary, returns = { ret }, example = example }
end
property("voxel_count", "The number of active voxels (those in the narrow band).",
  { "integer", "active voxels" }, 'S.log("%d voxels", v:voxel_count())')
property("voxel_size", "The voxel size.", { "number", "metres" }, 'local h = v:voxel_size()')
property("band", "The narrow band's half-width.", { "number", "voxels" }, 'local b = v:band()')
property("memory", "The memory the volume's grid holds.", { "integer", "bytes" }, 'S.log("%d bytes", v:memory())')
R.op {
  kind = "Volume", name = "bounds",
  summary = "The world bounds of the active voxels (min greater than max when empty).",
  returns = { { "table", "{x, y, z}: the minimum corner" }, { "table", "{x, y, z}: the maximum corner" } },
  example = 'local lo, hi = v:bounds()',
}
property("hash", "A content hash (XXH64, 16 hex digits) of the grid's voxel size, background, tiles and leaves: equal volumes hash equal; raises if it cannot be computed.",
  { "string", "16 hex digits" }, 'assert(a:hash() == b:hash())')

R.op {
  kind = "Volume", name = "save",
  summary = "Writes the volume to a `.vdb` file.",
  doc = [[The file is written whole or not at all (a temporary file renamed into
place). Use `S.out(name)` for a file in the run's output folder.]],
  args = { { "path", "outpath", doc = "the `.vdb` file to write (as given)" } },
  returns = { { "Volume", "the volume itself" } },
  example = 'v:save(S.out "terrain.vdb")',
}
