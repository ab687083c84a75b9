-- Material masks (report chapter 6; runtime/lua/l_image.c): up to four
-- scalar masks packed into one RGBA point attribute with named channels (the
-- glTF writer's COLOR_1, PLY's properties), and masks painted in an image and
-- read through the mesh's uvs.
local R = require "strata.registry"
local core = require "strata.core"


-- pack_masks' labels: {r = "sand", a = "wet"}
R.types.mask_labels = function(_, v)
  if type(v) ~= "table" or core.typeof(v) then return nil, "must be a table {r = label, g = ..., b = ..., a = ...}" end
  local out = {}
  for k, l in pairs(v) do
    if k ~= "r" and k ~= "g" and k ~= "b" and k ~= "a" then
      return nil, string.format("has key '%s' (the keys are r, g, b and a)", tostring(k))
    end
    if type(l) ~= "string" or l == "" then return nil, string.format("[%s] must be a non-empty string", k) end
    out[k] = l
  end
  return out
end
R.type_doc.mask_labels = "{r = label, ...}"
R.lua_type.mask_labels = "table<string, string>"

R.op {
  kind = "Mesh", name = "pack_masks",
  summary = "Packs up to four scalar masks into one float x4 point attribute (RGBA, clamped to [0, 1]) with named channels.",
  doc = [[Each of `r`, `g`, `b` and `a` is a float point attribute's name or an
Array with one value per point; a missing channel is 0 and every value is
clamped to [0, 1]. The result is the point attribute `name` (float x4). glTF
has one such slot, `COLOR_1`, which `save` fills from the attribute named
`mask` (the default); other names are for intermediate packs and PLY, which
writes any of them as `<name>_x` ... `<name>_w`. Each channel is labelled by its attribute's name, or by `labels`
(needed for an Array): the labels are int detail attributes
`"<name>:<label>" = channel` (0 for r ... 3 for a), the file formats' name-table
convention, and the glTF writer lists them in the primitive's extras
(`"strata_masks": {"COLOR_1": ["sand", "moss", "rock", "wet"]}`) so that an
engine material knows which channel is which. A new pack replaces the labels
of an older one of the same name. Labels are printable ASCII without spaces.]],
  options = {
    { "name", "string", "mask", doc = "the point attribute to write" },
    { "r", "point_mask", doc = "the red channel: a point attribute name or an Array" },
    { "g", "point_mask", doc = "the green channel" },
    { "b", "point_mask", doc = "the blue channel" },
    { "a", "point_mask", doc = "the alpha channel" },
    { "labels", "mask_labels", doc = "channel labels {r = \"sand\", ...}: override the attribute names, name Arrays" },
  },
  check = function(o)
    if o.r == nil and o.g == nil and o.b == nil and o.a == nil then
      return "give at least one channel (r, g, b or a): a point attribute name or an Array"
    end
    for k in pairs(o.labels or {}) do
      if o[k] == nil then return string.format("labels.%s names channel %s, which is not given", k, k) end
    end
  end,
  returns = { { "Mesh", "the mesh with the mask attribute and its channel labels" } },
  example = 'local m = game:pack_masks { r = "sand", g = "moss", b = "rock", a = wet, labels = { a = "wet" } }',
}

R.op {
  kind = "Mesh", name = "sample_image",
  summary = "Reads a painted mask: samples one channel of a PNG bilinearly at each point's uv into a float point attribute in [0, 1].",
  doc = [[The image is an input file: a relative path is the recipe folder's, and
under `--sandbox` it must lie where the recipe may read (as for `S.load`).
8- and 16-bit PNGs of any colour type; `channel` is `"r"`, `"g"`, `"b"`, `"a"`
(alpha; an opaque image gives 1) or `"luma"` (Rec. 709; a grey image gives its
grey). A grey image gives its grey for r, g and b too.

Where uv (0, 0) lands: strata's uvs have their origin at the bottom-left of
the image (OBJ's convention; the glTF writer stores `1 - v`, because glTF puts
(0, 0) at the image's top-left). With `flip_v = true` (the default), v = 0 is
the bottom row of the image and v = 1 the top: the pixel a texture exported
with the mesh shows at that point. `flip_v = false` reads v downwards from the
top row, for uvs already in glTF's top-left convention.
`wrap = "repeat"` tiles the image, `"clamp"` holds its edge pixels.

The uvs are the point attribute `uv` (or the one named), or else the vertex
(corner) attribute of that name: then each corner samples at its own uv and a
point takes the mean of its corners' samples, so at a UV seam (one point, a
different uv on each chart) both charts are read where they show that place.
A point no face uses gets 0.]],
  args = { { "path", "path", doc = "the PNG file" } },
  options = {
    { "name", "string", "paint", doc = "the point attribute to write" },
    { "channel", "string", "luma", choices = { "r", "g", "b", "a", "luma" }, doc = "the image channel to read" },
    { "uv", "string", "uv", doc = "the uv attribute (float x2, point or vertex)" },
    { "wrap", "string", "clamp", choices = { "clamp", "repeat" }, doc = "outside [0, 1] and between the edge pixels: hold the edges (a level's mask) or tile the image (a repeating texture)" },
    { "flip_v", "boolean", true, doc = "v runs upwards from the image's bottom row (strata's convention); false: downwards from the top" },
  },
  returns = { { "Mesh", "the mesh with the float point attribute" } },
  example = 'local m = game:sample_image("paint/moss.png", { name = "moss", channel = "g" })',
}
