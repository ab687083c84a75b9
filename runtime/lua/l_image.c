/* Material masks (report chapter 6: masks an engine shader blends textures
 * by): mesh:pack_masks packs up to four scalar masks into one float x4 point
 * attribute with named channels (the glTF writer's COLOR_1), and
 * mesh:sample_image reads a painted PNG through the mesh's uvs. Declared in
 * lua/strata/ops_image.lua; options arrive normalised.
 *
 * Channel names follow the name-table convention of the file formats
 * (docs/formats.md): an int detail attribute "<attribute>:<label>" whose
 * value is the component, like "group:<name>" face groups and
 * "asset:<name>" = index tables: "mask:sand" = 0, "mask:moss" = 1. */
#include "lua/lstrata.h"
#include "io/io.h"
#include <math.h>
#include <stdio.h>
#include <string.h>

static const char *const CHANNELS[4] = {"r", "g", "b", "a"};

/* A label is a PLY header word (printable ASCII, no spaces) so that every
 * writer can store it (PLY keeps name tables in header comments). */
static int label_ok(const char *s) {
    if (!*s) return 0;
    for (; *s; s++)
        if ((unsigned char)*s <= 0x20 || (unsigned char)*s >= 0x7F) return 0;
    return 1;
}

static float clamp01(float v) { return v > 0 ? (v < 1 ? v : 1) : 0; } /* NaN -> 0 */

/* Mesh.pack_masks(mesh, {name, r, g, b, a, labels}) -> mesh */
static int l_pack_masks(lua_State *L) {
    const char *who = "mesh:pack_masks";
    strata_geo *g = strata_lua_check_mesh(L, 1);
    const char *name = strata_lua_get_string(L, 2, "name");
    const float *src[4] = {NULL, NULL, NULL, NULL};
    const char *labels[4] = {NULL, NULL, NULL, NULL};
    int any = 0;
    lua_getfield(L, 2, "labels");
    int labels_idx = lua_gettop(L);
    for (int c = 0; c < 4; c++) {
        lua_getfield(L, 2, CHANNELS[c]);
        int idx = lua_gettop(L);
        if (lua_isnil(L, idx)) continue;
        if (lua_type(L, idx) == LUA_TSTRING) labels[c] = lua_tostring(L, idx);
        src[c] = strata_lua_point_floats(L, idx, g, who, CHANNELS[c]); /* the values stay on the stack */
        any = 1;
        if (lua_istable(L, labels_idx)) {
            lua_getfield(L, labels_idx, CHANNELS[c]);
            if (lua_type(L, -1) == LUA_TSTRING) labels[c] = lua_tostring(L, -1); /* the labels table keeps it */
            lua_pop(L, 1);
        }
        if (!labels[c])
            return strata_lua_error(L, "%s: channel %s is an Array: give it a name in labels (labels = { %s = \"wet\" })", who,
                                    CHANNELS[c], CHANNELS[c]);
    }
    if (!any) return strata_lua_error(L, "%s: give at least one channel (r, g, b or a): a point attribute name or an Array", who);
    for (int c = 0; c < 4; c++) {
        if (!labels[c]) continue;
        if (!label_ok(labels[c]))
            return strata_lua_error(L, "%s: the label of channel %s, '%s', must be printable ASCII without spaces", who,
                                    CHANNELS[c], labels[c]);
        if (strlen(name) + 1 + strlen(labels[c]) >= STRATA_ATTR_NAME_MAX)
            return strata_lua_error(L, "%s: '%s:%s' is longer than %d characters (name and label of channel %s)", who,
                                    name, labels[c], STRATA_ATTR_NAME_MAX - 1, CHANNELS[c]);
        for (int d = 0; d < c; d++)
            if (labels[d] && !strcmp(labels[d], labels[c]))
                return strata_lua_error(L, "%s: channels %s and %s are both labelled '%s'", who, CHANNELS[d], CHANNELS[c],
                                        labels[c]);
    }
    strata_context *ctx = strata_lua_ctx(L);
    strata_geo **out = strata_lua_new_geo(L);
    int slot = lua_gettop(L);
    *out = strata_geo_clone(g);
    if (!*out) return strata_lua_error(L, "%s: out of memory copying the mesh", who);
    strata_geo *m = *out;
    /* the old labels of this attribute go: a repack names its own channels */
    size_t nl = strlen(name);
    for (size_t i = m->nattrs; i-- > 0;) {
        const strata_attr *d = &m->attrs[i];
        if (d->cls == STRATA_DETAIL && d->type == STRATA_INT && !strncmp(d->name, name, nl) && d->name[nl] == ':') {
            char old[STRATA_ATTR_NAME_MAX];
            snprintf(old, sizeof old, "%s", d->name);
            strata_geo_remove(m, STRATA_DETAIL, old);
        }
    }
    float *mask = strata_geo_add(ctx, m, STRATA_POINT, name, STRATA_FLOAT, 4);
    if (!mask) {
        if (strata_last_status(ctx) == STRATA_ERR_INVALID)
            return strata_lua_error(L, "%s: option 'name': %s", who, strata_last_error(ctx));
        return strata_lua_raise(L);
    }
    for (size_t i = 0; i < m->npoints; i++)
        for (int c = 0; c < 4; c++) mask[4 * i + (size_t)c] = src[c] ? clamp01(src[c][i]) : 0.0f;
    for (int c = 0; c < 4; c++) {
        if (!labels[c]) continue;
        char dname[STRATA_ATTR_NAME_MAX];
        snprintf(dname, sizeof dname, "%s:%s", name, labels[c]);
        int32_t *d = strata_geo_add(ctx, m, STRATA_DETAIL, dname, STRATA_INT, 1);
        if (!d) return strata_lua_raise(L);
        d[0] = c;
    }
    strata_lua_geo_ready(L, slot);
    return 1;
}

/* ---- painted masks ---- */

typedef struct image {
    const float *px; /* w * h, rows top to bottom */
    int w, h;
    int repeat, flip_v;
} image;

/* Bilinear sample at uv. Pixel centres sit at ((i + 0.5) / w, (j + 0.5) / h)
 * measured from the top-left corner (glTF's image convention, spec 3.8.4.1);
 * strata's v runs upwards (OBJ's convention; the glTF writer stores 1 - v), so
 * with flip_v the row is taken from 1 - v: the pixel the exported texture
 * shows at that place. repeat wraps both axes, clamp holds the edge pixels. */
static float sample(const image *im, double u, double v) {
    double t = im->flip_v ? 1.0 - v : v;
    double x = u * im->w - 0.5, y = t * im->h - 0.5;
    long x0, y0, x1, y1;
    if (im->repeat) {
        x = fmod(x, (double)im->w);
        if (x < 0) x += im->w;
        y = fmod(y, (double)im->h);
        if (y < 0) y += im->h;
        x0 = (long)floor(x), y0 = (long)floor(y);
        if (x0 >= im->w) x0 = im->w - 1; /* x + w rounded up to w */
        if (y0 >= im->h) y0 = im->h - 1;
        x1 = (x0 + 1) % im->w, y1 = (y0 + 1) % im->h;
    } else {
        x = x < 0 ? 0 : x > im->w - 1 ? im->w - 1 : x;
        y = y < 0 ? 0 : y > im->h - 1 ? im->h - 1 : y;
        x0 = (long)floor(x), y0 = (long)floor(y);
        x1 = x0 + 1 < im->w ? x0 + 1 : x0, y1 = y0 + 1 < im->h ? y0 + 1 : y0;
    }
    double fx = x - (double)x0, fy = y - (double)y0;
    const float *r0 = im->px + (size_t)y0 * (size_t)im->w, *r1 = im->px + (size_t)y1 * (size_t)im->w;
    double top = r0[x0] + fx * (r0[x1] - r0[x0]), bottom = r1[x0] + fx * (r1[x1] - r1[x0]);
    return clamp01((float)(top + fy * (bottom - top)));
}

/* Mesh.sample_image(mesh, path, {name, channel, uv, wrap, flip_v}) -> mesh */
static int l_sample_image(lua_State *L) {
    const char *who = "mesh:sample_image";
    strata_geo *g = strata_lua_check_mesh(L, 1);
    const char *path = luaL_checkstring(L, 2);
    const char *name = strata_lua_get_string(L, 3, "name");
    const char *channel = strata_lua_get_string(L, 3, "channel");
    const char *uvname = strata_lua_get_string(L, 3, "uv");
    const char *wrap = strata_lua_get_string(L, 3, "wrap");
    int flip_v = strata_lua_get_bool(L, 3, "flip_v");
    strata_lua_check_read(L, who, path);
    strata_png_channel ch = !strcmp(channel, "r") ? STRATA_PNG_RED : !strcmp(channel, "g") ? STRATA_PNG_GREEN
                          : !strcmp(channel, "b") ? STRATA_PNG_BLUE : !strcmp(channel, "a") ? STRATA_PNG_ALPHA
                          : STRATA_PNG_LUMA;
    const strata_attr *uv = strata_geo_find(g, STRATA_POINT, uvname);
    if (!uv || uv->type != STRATA_FLOAT || uv->components < 2) uv = strata_geo_find(g, STRATA_VERTEX, uvname);
    if (!uv || uv->type != STRATA_FLOAT || uv->components < 2)
        return strata_lua_error(L, "%s: %s: the mesh has no float point or vertex attribute '%s' with 2 components "
                                "(give it uvs first, e.g. mesh:project_uvs, or name another with uv = ...)",
                                who, path, uvname);
    const float *uvs = uv->data->data;
    int per_corner = uv->cls == STRATA_VERTEX;
    size_t nuv = per_corner ? g->ncorners : g->npoints;
    for (size_t i = 0; i < nuv * (size_t)uv->components; i++)
        if (!isfinite(uvs[i]))
            return strata_lua_error(L, "%s: %s: %s '%s' of %s %zu is not finite", who, path,
                                    per_corner ? "vertex" : "point", uvname, per_corner ? "corner" : "point",
                                    i / (size_t)uv->components);
    strata_context *ctx = strata_lua_ctx(L);
    strata_geo **out = strata_lua_new_geo(L);
    int slot = lua_gettop(L);
    *out = strata_geo_clone(g);
    if (!*out) return strata_lua_error(L, "%s: out of memory copying the mesh", who);
    /* a mean of corner samples needs a count per point (the userdata goes with the GC) */
    unsigned *count = per_corner ? lua_newuserdatauv(L, (g->npoints ? g->npoints : 1) * sizeof *count, 0) : NULL;
    float *dst = strata_geo_add(ctx, *out, STRATA_POINT, name, STRATA_FLOAT, 1);
    if (!dst) {
        if (strata_last_status(ctx) == STRATA_ERR_INVALID)
            return strata_lua_error(L, "%s: option 'name': %s", who, strata_last_error(ctx));
        return strata_lua_raise(L);
    }
    float *px = NULL;
    image im = {NULL, 0, 0, !strcmp(wrap, "repeat"), flip_v};
    if (strata_png_read_channel(ctx, path, ch, &im.w, &im.h, &px)) return strata_lua_error(L, "%s: %s", who, strata_last_error(ctx));
    im.px = px;
    strata_status s = STRATA_OK;
    if (!per_corner) {
        for (size_t i = 0; i < g->npoints && !s; i++) {
            if (i % STRATA_IO_POLL == 0) s = strata_check_stop(ctx, who);
            dst[i] = sample(&im, uvs[(size_t)uv->components * i], uvs[(size_t)uv->components * i + 1]);
        }
    } else {
        /* Each corner samples at its own uv and a point takes the mean of its
         * corners' samples: at a seam, where a point has one uv per chart,
         * both charts are sampled where they show that place (averaging the
         * uvs instead would land between the charts). */
        memset(count, 0, (g->npoints ? g->npoints : 1) * sizeof *count);
        memset(dst, 0, g->npoints * sizeof *dst); /* an attribute replaced in place keeps its old values */
        const uint32_t *cp = strata_geo_corners(g);
        for (size_t c = 0; c < g->ncorners && !s; c++) {
            if (c % STRATA_IO_POLL == 0) s = strata_check_stop(ctx, who);
            dst[cp[c]] += sample(&im, uvs[(size_t)uv->components * c], uvs[(size_t)uv->components * c + 1]);
            count[cp[c]]++;
        }
        for (size_t i = 0; i < g->npoints; i++) dst[i] = count[i] ? clamp01(dst[i] / (float)count[i]) : 0.0f;
    }
    strata_free(px);
    if (s) return strata_lua_raise(L);
    lua_settop(L, slot);
    strata_lua_geo_ready(L, slot);
    return 1;
}

void strata_lua_open_image(lua_State *L) {
    static const luaL_Reg fns[] = {{"Mesh.pack_masks", l_pack_masks}, {"Mesh.sample_image", l_sample_image}, {NULL, NULL}};
    strata_lua_register(L, fns);
}
