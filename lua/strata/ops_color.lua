-- Colour (report chapter 6; runtime/lua/l_color.c): per-point ambient
-- occlusion and a sun term, the inputs of the mask chain.
local R = require "strata.registry"

R.op {
  kind = "Mesh", name = "ambient_occlusion",
  summary = "Per-point ambient occlusion in [0, 1] (1 = open sky) from cosine-weighted hemisphere rays (Embree).",
  doc = [[Each point casts `rays` rays over the hemisphere around its normal `N`
(computed when missing), cosine-weighted, from `bias` metres off the surface;
the value is the fraction that travel `distance` metres without hitting the
mesh (or one of `occluders`). Cosine weighting makes that fraction the
cosine-weighted visibility itself: a point on an open plane gets 1, a point
inside a closed box 0, a floor gets darker towards a wall. Directions come
from the counter-based RNG keyed by `seed`, the point and the ray, so the
result is the same for any thread count. Stored as the float point attribute
`name`. The report's chain: `ao ^ 7`, smoothed, times `clamp(N.y, 0, 1)`.]],
  options = {
    { "rays", "integer", 64, min = 1, max = 65536, doc = "rays per point" },
    { "distance", "number", 10, gt = 0, unit = "m", doc = "how far a ray looks for an occluder" },
    { "bias", "number", 0.01, min = 0, unit = "m", doc = "how far off the surface a ray starts, along the normal" },
    { "seed", "integer", 0, min = 0, doc = "the directions' random seed" },
    { "name", "string", "ao", doc = "the point attribute to write" },
    { "occluders", "Meshes", doc = "more meshes that block rays (rocks, props); the mesh itself always does" },
  },
  returns = {
    { "Mesh", "the mesh with the point attribute" },
    { "table", "report {rays}: rays cast" },
  },
  example = 'local lit = game:ambient_occlusion { rays = 64, distance = 10 }',
}

R.op {
  kind = "Mesh", name = "light",
  summary = "Per-point sun term: max(0, N . sun), 0 where the sun is blocked (the report's lighting pass).",
  doc = [[`sun` is the direction towards the sun (any length). With `shadows`, a
ray from `bias` metres off each lit point towards the sun that hits the mesh
(or one of `occluders`) within `distance` metres puts the point in shadow (0). Stored as the float
point attribute `name`. The same for any thread count.]],
  options = {
    { "sun", "vec3", required = true, no_scalar = true, doc = "the direction towards the sun {x, y, z}" },
    { "shadows", "boolean", true, doc = "cast shadow rays" },
    { "distance", "number", 1000, gt = 0, unit = "m", doc = "how far a shadow ray looks for an occluder" },
    { "bias", "number", 0.01, min = 0, unit = "m", doc = "how far off the surface a shadow ray starts" },
    { "name", "string", "light", doc = "the point attribute to write" },
    { "occluders", "Meshes", doc = "more meshes that cast shadows; the mesh itself always does" },
  },
  returns = { { "Mesh", "the mesh with the point attribute" } },
  example = 'local m = game:light { sun = { 0.4, 1, 0.2 } }',
}
