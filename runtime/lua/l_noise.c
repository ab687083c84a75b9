/* Lua bindings for the noise library (runtime/geo/noise*.c) and layered,
 * masked displacement (runtime/geo/displace.c). The operations (S.noise.sample,
 * value, range and geometry:displace) are declared, documented and checked in
 * lua/strata/ops_noise.lua, which also normalises the tables: these helpers get
 * flat, checked arguments.
 *   A spec arrives as a chain: a list of complete flat spec tables, chain[1]
 *   the spec and chain[k + 1] the warp noise of chain[k] (which then has
 *   warp_amplitude). Every field is present; the enums are strings.
 *   _noise_sample(chain, points) -> Array      points: a geometry, a vec3 Array, or {x1, y1, z1, x2, ...}
 *   _noise_value(chain, x, y, z) -> number
 *   _noise_range(chain)          -> lo, hi
 *   _displace(geo, chains, amplitudes, inverts, offsets, direction | nil, mask | nil) -> geo, {min, max, moved}
 * Numbers are converted exactly as before the registry: each option's Lua
 * number (a double) cast to float once. */
#include "lua/lstrata.h"
#include "geo/displace.h"
#include "geo/noise.h"
#include <string.h>

#define DEPTH (STRATA_NOISE_MAX_WARP_DEPTH + 1) /* a spec and the warps it nests */
#define MAX_LAYERS 64                           /* ops_noise.lua's MAX_LAYERS */

/* Raises the context's last error under the op's display name ("S.noise.sample:
 * ..."), in place of the core's own "noise: " / "displace: " prefix. */
static int raise_as(lua_State *L, const char *display) {
    strata_context *ctx = strata_lua_ctx(L);
    const char *m = strata_last_error(ctx);
    if (!m || !*m) m = strata_status_name(strata_last_status(ctx));
    static const char *const prefixes[] = {"noise: ", "displace: ", NULL};
    for (int i = 0; prefixes[i]; i++) {
        size_t n = strlen(prefixes[i]);
        if (strncmp(m, prefixes[i], n) == 0) { m += n; break; }
    }
    return strata_lua_error(L, "%s: %s", display, m);
}

/* The index of the string field name of the table at idx in names (the
 * declaration's choices: anything else is a mismatch with ops_noise.lua). */
static int pick(lua_State *L, int idx, const char *name, const char *const *names) {
    const char *v = strata_lua_get_string(L, idx, name);
    for (int i = 0; v && names[i]; i++)
        if (strcmp(v, names[i]) == 0) return i;
    return strata_lua_error(L, "internal: noise spec field '%s' is '%s'", name, v ? v : "nil");
}

/* Reads the chain at idx into specs[0..] (DEPTH of them); display names the op
 * for the core's check, which stays the last word. */
static void read_chain(lua_State *L, int idx, strata_noise_spec *specs, const char *display) {
    static const char *const types[] = {"perlin", "simplex", "worley", "veins", NULL};
    static const char *const features[] = {"f1", "f2", "f2-f1", NULL};
    static const char *const metrics[] = {"euclidean", "manhattan", "chebyshev", NULL};
    static const char *const bases[] = {"cellular", "gradient", NULL};
    static const char *const fractals[] = {"none", "fbm", "turbulence", NULL};
    idx = lua_absindex(L, idx);
    size_t n = lua_type(L, idx) == LUA_TTABLE ? (size_t)lua_rawlen(L, idx) : 0;
    if (n < 1 || n > DEPTH) strata_lua_error(L, "internal: a noise chain of %d specs", (int)n);
    memset(specs, 0, DEPTH * sizeof *specs);
    for (size_t i = 0; i < n; i++) {
        if (lua_rawgeti(L, idx, (lua_Integer)i + 1) != LUA_TTABLE) strata_lua_error(L, "internal: noise chain entry");
        int t = lua_gettop(L);
        strata_noise_spec *s = &specs[i];
        strata_noise_spec_default(s);
        s->type = (strata_noise_type)pick(L, t, "type", types);
        strata_lua_get_vecf(L, t, "frequency", s->frequency, 3);
        strata_lua_get_vecf(L, t, "offset", s->offset, 3);
        s->seed = (uint64_t)strata_lua_get_integer(L, t, "seed");
        s->feature = (strata_worley_feature)pick(L, t, "feature", features);
        s->metric = (strata_worley_metric)pick(L, t, "metric", metrics);
        s->jitter = (float)strata_lua_get_number(L, t, "jitter");
        s->veins_base = (strata_veins_base)pick(L, t, "base", bases);
        s->veins_width = (float)strata_lua_get_number(L, t, "width");
        s->fractal = (strata_fractal_mode)pick(L, t, "fractal", fractals);
        s->octaves = (int)strata_lua_get_integer(L, t, "octaves");
        s->lacunarity = (float)strata_lua_get_number(L, t, "lacunarity");
        s->gain = (float)strata_lua_get_number(L, t, "gain");
        if (i + 1 < n) {
            strata_lua_get_vecf(L, t, "warp_amplitude", s->warp_amplitude, 3);
            s->warp = &specs[i + 1];
        }
        lua_settop(L, t - 1);
    }
    if (strata_noise_spec_check(strata_lua_ctx(L), specs)) raise_as(L, display);
}

/* A spec chain in a userdata left on the stack (so an error cannot leak it). */
static strata_noise_spec *check_chain(lua_State *L, int idx, const char *display) {
    idx = lua_absindex(L, idx);
    strata_noise_spec *specs = lua_newuserdatauv(L, DEPTH * sizeof *specs, 0);
    read_chain(L, idx, specs, display);
    return specs;
}

/* Points to sample: a geometry's P, a 3-component Array, or a flat list of 3n
 * numbers. May push a userdata holding a float copy (left on the stack). */
static const float *sample_points(lua_State *L, int idx, size_t *n) {
    lgeo *u = luaL_testudata(L, idx, STRATA_MESH_MT);
    if (!u) u = luaL_testudata(L, idx, STRATA_POINTS_MT);
    if (!u) u = luaL_testudata(L, idx, STRATA_CURVE_MT);
    if (u) {
        if (!u->g) strata_lua_error(L, "S.noise.sample: released geometry");
        *n = u->g->npoints;
        return strata_geo_P(u->g);
    }
    larray *a = luaL_testudata(L, idx, STRATA_ARRAY_MT);
    if (a) {
        if (!a->buf) strata_lua_error(L, "S.noise.sample: released strata.Array");
        if (a->comps != 3) strata_lua_error(L, "S.noise.sample: the Array must hold vec3 positions (it has %d components)", a->comps);
        *n = a->n;
        if (a->type == STRATA_FLOAT) return a->buf->data;
        float *c = lua_newuserdatauv(L, (a->n ? a->n : 1) * 3 * sizeof *c, 0);
        for (size_t i = 0; i < 3 * a->n; i++) c[i] = (float)((const int32_t *)a->buf->data)[i];
        return c;
    }
    luaL_checktype(L, idx, LUA_TTABLE);
    size_t m = (size_t)lua_rawlen(L, idx);
    if (m % 3) strata_lua_error(L, "internal: S.noise.sample: %d coordinates", (int)m);
    float *c = lua_newuserdatauv(L, (m ? m : 1) * sizeof *c, 0);
    for (size_t i = 0; i < m; i++) {
        lua_rawgeti(L, idx, (lua_Integer)i + 1);
        c[i] = (float)lua_tonumber(L, -1);
        lua_pop(L, 1);
    }
    *n = m / 3;
    return c;
}

/* _noise_sample(chain, points) -> Array */
static int l_sample(lua_State *L) {
    lua_settop(L, 2);
    strata_noise_spec *s = check_chain(L, 1, "S.noise.sample");
    size_t n = 0;
    const float *P = sample_points(L, 2, &n);
    strata_context *ctx = strata_lua_ctx(L);
    size_t bytes;
    if (strata_mul_overflow(n, sizeof(float), &bytes) || bytes > strata_context_memory_cap(ctx))
        strata_lua_error(L, "S.noise.sample: %d values are more than the memory cap", (int)n);
    larray *a = strata_lua_new_array(L); /* userdata first: __gc releases the buffer on an error */
    a->buf = strata_buffer_new(bytes ? bytes : 4);
    if (!a->buf) strata_lua_error(L, "S.noise.sample: out of memory");
    if (strata_noise_eval(ctx, s, P, n, a->buf->data)) return raise_as(L, "S.noise.sample");
    a->n = n;
    a->comps = 1;
    a->type = STRATA_FLOAT;
    return 1;
}

/* _noise_value(chain, x, y, z) -> number */
static int l_value(lua_State *L) {
    lua_settop(L, 4);
    float p[3];
    for (int k = 0; k < 3; k++) p[k] = (float)luaL_checknumber(L, 2 + k);
    strata_noise_spec *s = check_chain(L, 1, "S.noise.value");
    lua_pushnumber(L, strata_noise_eval1(s, p[0], p[1], p[2]));
    return 1;
}

/* _noise_range(chain) -> lo, hi */
static int l_range(lua_State *L) {
    lua_settop(L, 1);
    strata_noise_spec *s = check_chain(L, 1, "S.noise.range");
    float lo, hi;
    strata_noise_range(s, &lo, &hi);
    lua_pushnumber(L, lo);
    lua_pushnumber(L, hi);
    return 2;
}

/* _displace(geo, chains, amplitudes, inverts, offsets, direction | nil, mask | nil) -> geo, {min, max, moved} */
static int l_displace(lua_State *L) {
    lua_settop(L, 7);
    strata_geo *g = strata_lua_check_geo(L, 1);
    strata_context *ctx = strata_lua_ctx(L);
    size_t nl = (size_t)lua_rawlen(L, 2);
    if (nl < 1 || nl > MAX_LAYERS) strata_lua_error(L, "internal: geometry:displace: %d layers", (int)nl);
    /* C arrays in userdata (left on the stack), so an error cannot leak them */
    strata_displace_layer *layers = lua_newuserdatauv(L, nl * sizeof *layers, 0);
    strata_noise_spec *specs = lua_newuserdatauv(L, nl * DEPTH * sizeof *specs, 0);
    for (size_t l = 0; l < nl; l++) {
        lua_rawgeti(L, 2, (lua_Integer)l + 1);
        read_chain(L, -1, specs + l * DEPTH, "geometry:displace");
        lua_pop(L, 1);
        lua_rawgeti(L, 3, (lua_Integer)l + 1);
        lua_rawgeti(L, 4, (lua_Integer)l + 1);
        lua_rawgeti(L, 5, (lua_Integer)l + 1);
        layers[l].noise = specs + l * DEPTH;
        layers[l].amplitude = (float)lua_tonumber(L, -3);
        layers[l].invert = lua_toboolean(L, -2);
        layers[l].offset = (float)lua_tonumber(L, -1);
        lua_pop(L, 3);
    }
    float dir[3];
    int use_dir = !lua_isnil(L, 6);
    if (use_dir)
        for (int k = 0; k < 3; k++) {
            lua_rawgeti(L, 6, k + 1);
            dir[k] = (float)lua_tonumber(L, -1);
            lua_pop(L, 1);
        }
    const float *mask = lua_isnil(L, 7) ? NULL : strata_lua_point_floats(L, 7, g, "geometry:displace", "mask"); /* its data stays alive on the stack */

    /* userdata first: the copy is modified in place in its slot (__gc releases it on an error) */
    strata_geo **out = strata_lua_new_geo(L);
    *out = strata_geo_clone(g);
    if (!*out) return strata_lua_error(L, "geometry:displace: out of memory");
    strata_lua_geo_ready(L, -1);
    strata_geo *c = *out;
    const float *N = NULL;
    if (!use_dir) {
        const strata_attr *na = strata_geo_find(c, STRATA_POINT, "N");
        if (!na) {
            if (c->nfaces == 0)
                strata_lua_error(L, "geometry:displace: the geometry has no point normals 'N' and no faces to compute them; give along = {x, y, z}");
            if (strata_geo_compute_normals(ctx, c)) return raise_as(L, "geometry:displace");
            na = strata_geo_find(c, STRATA_POINT, "N");
        }
        if (!na || na->type != STRATA_FLOAT || na->components != 3)
            strata_lua_error(L, "geometry:displace: point attribute 'N' must be float x 3");
        N = na->data->data;
    }
    float *P = strata_geo_P_write(c);
    if (!P && c->npoints) strata_lua_error(L, "geometry:displace: out of memory");
    strata_displace_opts o = {layers, nl, mask, use_dir ? dir : NULL};
    strata_displace_stats st;
    /* in place: every point reads its own input before writing it */
    if (strata_displace(ctx, P, N, c->npoints, &o, P, &st)) return raise_as(L, "geometry:displace");
    if (c->nfaces && st.moved && strata_geo_compute_normals(ctx, c)) return raise_as(L, "geometry:displace");
    lua_createtable(L, 0, 3);
    lua_pushnumber(L, st.min); lua_setfield(L, -2, "min");
    lua_pushnumber(L, st.max); lua_setfield(L, -2, "max");
    lua_pushinteger(L, (lua_Integer)st.moved); lua_setfield(L, -2, "moved");
    return 2;
}

void strata_lua_open_noise(lua_State *L) {
    /* helpers of the Lua-implemented ops in lua/strata/ops_noise.lua */
    static const luaL_Reg fns[] = {{"_noise_sample", l_sample}, {"_noise_value", l_value}, {"_noise_range", l_range},
                                   {"_displace", l_displace}, {NULL, NULL}};
    strata_lua_register(L, fns);
}
