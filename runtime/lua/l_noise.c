/* Lua bindings for the noise library (runtime/geo/noise*.c) and layered,
 * masked displacement (runtime/geo/displace.c):
 *   S.noise.sample(spec, geo | Array of vec3 | {{x, y, z}, ...}) -> Array (one float per point)
 *   S.noise.value(spec, x, y, z)                                 -> number
 *   S.noise.range(spec)                                          -> lo, hi
 *   geo:displace{along = "N" | {x, y, z}, mask = Array | "attr", layers = {{noise = spec,
 *                amplitude = m, invert = false, offset = 0}, ...}} -> geo, {min, max, moved}
 * A spec is a table (docs/noise.md):
 *   {type = "perlin" | "simplex" | "worley" | "veins", frequency = f | {fx, fy, fz}, offset = o | {x, y, z},
 *    seed = n, feature = "f1" | "f2" | "f2-f1", metric = "euclidean" | "manhattan" | "chebyshev",
 *    jitter = 0..1, base = "cellular" | "gradient", width = 0..1, fractal = "none" | "fbm" | "turbulence",
 *    octaves = 1..16, lacunarity, gain, warp = {noise = spec, amplitude = m | {ax, ay, az}}}
 * Unknown keys, keys that do not apply to the type and bad values raise an
 * error naming the option (and where it sits, e.g. "displace: layers[2].noise.warp.noise"). */
#include "lua/lstrata.h"
#include "geo/displace.h"
#include "geo/noise.h"
#include <math.h>
#include <string.h>

#define DEPTH (STRATA_NOISE_MAX_WARP_DEPTH + 1) /* a spec and the warps it nests */
#define MAX_LAYERS 64

static const char *const SPEC_KEYS[] = {"type", "frequency", "offset", "seed", "feature", "metric", "jitter", "base",
                                        "width", "fractal", "octaves", "lacunarity", "gain", "warp", NULL};

/* Pushes field name of the table at idx; returns its type. */
static int field(lua_State *L, int idx, const char *name) { return lua_getfield(L, idx, name); }

static const char *opt_string(lua_State *L, int idx, const char *what, const char *name) {
    int t = field(L, idx, name);
    if (t == LUA_TNIL) { lua_pop(L, 1); return NULL; }
    if (t != LUA_TSTRING) strata_lua_error(L, "%s: option '%s' must be a string, got %s", what, name, luaL_typename(L, -1));
    const char *s = lua_tostring(L, -1);
    lua_pop(L, 1); /* the table keeps the string alive */
    return s;
}

static int opt_num(lua_State *L, int idx, const char *what, const char *name, double *out) {
    int t = field(L, idx, name);
    if (t == LUA_TNIL) { lua_pop(L, 1); return 0; }
    if (t != LUA_TNUMBER) strata_lua_error(L, "%s: option '%s' must be a number, got %s", what, name, luaL_typename(L, -1));
    *out = lua_tonumber(L, -1);
    lua_pop(L, 1);
    return 1;
}

/* a number or a table of 3 numbers; each must be finite as a float and >= min_value (when has_min) */
static int opt_vec3(lua_State *L, int idx, const char *what, const char *name, float out[3], int has_min, double min_value) {
    int t = field(L, idx, name);
    double v[3];
    if (t == LUA_TNIL) { lua_pop(L, 1); return 0; }
    if (t == LUA_TNUMBER) v[0] = v[1] = v[2] = lua_tonumber(L, -1);
    else if (t == LUA_TTABLE) {
        if (lua_rawlen(L, -1) != 3) strata_lua_error(L, "%s: option '%s' must be a number or {x, y, z}, got a table of %d", what, name, (int)lua_rawlen(L, -1));
        for (int k = 0; k < 3; k++) {
            if (lua_rawgeti(L, -1, k + 1) != LUA_TNUMBER)
                strata_lua_error(L, "%s: option '%s'[%d] must be a number, got %s", what, name, k + 1, luaL_typename(L, -1));
            v[k] = lua_tonumber(L, -1);
            lua_pop(L, 1);
        }
    } else strata_lua_error(L, "%s: option '%s' must be a number or {x, y, z}, got %s", what, name, luaL_typename(L, -1));
    lua_pop(L, 1);
    for (int k = 0; k < 3; k++) {
        if (!isfinite(v[k]) || !isfinite((float)v[k]))
            strata_lua_error(L, "%s: option '%s' must be finite (got %f)", what, name, v[k]);
        if (has_min && v[k] < min_value) strata_lua_error(L, "%s: option '%s' must be >= %f (got %f)", what, name, min_value, v[k]);
        out[k] = (float)v[k];
    }
    return 1;
}

static int pick(lua_State *L, const char *what, const char *name, const char *value, const char *const *names) {
    for (int i = 0; names[i]; i++)
        if (strcmp(value, names[i]) == 0) return i;
    luaL_Buffer b;
    luaL_buffinit(L, &b);
    for (int i = 0; names[i]; i++) {
        if (i) luaL_addstring(&b, ", ");
        luaL_addstring(&b, names[i]);
    }
    luaL_pushresult(&b);
    return strata_lua_error(L, "%s: option '%s' must be one of %s (got '%s')", what, name, lua_tostring(L, -1), value);
}

static int has(lua_State *L, int idx, const char *name) {
    int t = field(L, idx, name);
    lua_pop(L, 1);
    return t != LUA_TNIL;
}

/* Parses the spec table at idx into specs[0] (its warps into specs[1], ...). */
static void parse_spec(lua_State *L, int idx, const char *what, strata_noise_spec *specs, int depth) {
    idx = lua_absindex(L, idx);
    if (lua_type(L, idx) != LUA_TTABLE) strata_lua_error(L, "%s: a noise spec must be a table, got %s", what, luaL_typename(L, idx));
    strata_lua_check_keys(L, idx, what, SPEC_KEYS, 0);
    strata_noise_spec *s = &specs[0];
    strata_noise_spec_default(s);
    static const char *const types[] = {"perlin", "simplex", "worley", "veins", NULL};
    const char *type = opt_string(L, idx, what, "type");
    if (!type) strata_lua_error(L, "%s: option 'type' is required (perlin, simplex, worley, veins)", what);
    s->type = (strata_noise_type)pick(L, what, "type", type, types);
    /* options that only some types read: an error rather than silently ignored */
    static const char *const cell_only[] = {"feature", NULL};
    static const char *const veins_only[] = {"base", "width", NULL};
    static const char *const cellular[] = {"metric", "jitter", NULL};
    for (int i = 0; cell_only[i]; i++)
        if (s->type != STRATA_NOISE_WORLEY && has(L, idx, cell_only[i]))
            strata_lua_error(L, "%s: option '%s' applies to type 'worley' only (this is '%s')", what, cell_only[i], type);
    for (int i = 0; veins_only[i]; i++)
        if (s->type != STRATA_NOISE_VEINS && has(L, idx, veins_only[i]))
            strata_lua_error(L, "%s: option '%s' applies to type 'veins' only (this is '%s')", what, veins_only[i], type);
    for (int i = 0; cellular[i]; i++)
        if (s->type != STRATA_NOISE_WORLEY && s->type != STRATA_NOISE_VEINS && has(L, idx, cellular[i]))
            strata_lua_error(L, "%s: option '%s' applies to types 'worley' and 'veins' only (this is '%s')", what, cellular[i], type);

    opt_vec3(L, idx, what, "frequency", s->frequency, 1, 0);
    opt_vec3(L, idx, what, "offset", s->offset, 0, 0);
    if (field(L, idx, "seed") != LUA_TNIL) {
        int ok = 0;
        lua_Integer v = lua_tointegerx(L, -1, &ok);
        if (!ok) strata_lua_error(L, "%s: option 'seed' must be a whole number, got %s", what, luaL_tolstring(L, -1, NULL));
        s->seed = (uint64_t)v;
    }
    lua_pop(L, 1);
    static const char *const features[] = {"f1", "f2", "f2-f1", NULL};
    static const char *const metrics[] = {"euclidean", "manhattan", "chebyshev", NULL};
    static const char *const bases[] = {"cellular", "gradient", NULL};
    static const char *const fractals[] = {"none", "fbm", "turbulence", NULL};
    const char *v;
    if ((v = opt_string(L, idx, what, "feature"))) s->feature = (strata_worley_feature)pick(L, what, "feature", v, features);
    if ((v = opt_string(L, idx, what, "metric"))) s->metric = (strata_worley_metric)pick(L, what, "metric", v, metrics);
    if ((v = opt_string(L, idx, what, "base"))) s->veins_base = (strata_veins_base)pick(L, what, "base", v, bases);
    double d;
    if (opt_num(L, idx, what, "jitter", &d)) {
        if (!(d >= 0 && d <= 1)) strata_lua_error(L, "%s: option 'jitter' must be 0 to 1 (got %f)", what, d);
        s->jitter = (float)d;
    }
    if (opt_num(L, idx, what, "width", &d)) {
        if (!(d > 0 && d <= 1)) strata_lua_error(L, "%s: option 'width' must be > 0 and <= 1 (got %f)", what, d);
        s->veins_width = (float)d;
    }
    int fractal_given = 0;
    if ((v = opt_string(L, idx, what, "fractal"))) { s->fractal = (strata_fractal_mode)pick(L, what, "fractal", v, fractals); fractal_given = 1; }
    int oct_given = has(L, idx, "octaves"), lac_given = has(L, idx, "lacunarity"), gain_given = has(L, idx, "gain");
    if (!fractal_given && (oct_given || lac_given || gain_given)) s->fractal = STRATA_FRACTAL_FBM;
    if (s->fractal == STRATA_FRACTAL_NONE && (oct_given || lac_given || gain_given))
        strata_lua_error(L, "%s: options 'octaves', 'lacunarity' and 'gain' need fractal = 'fbm' or 'turbulence' (fractal is 'none')", what);
    if (oct_given) {
        field(L, idx, "octaves");
        int ok = 0;
        lua_Integer o = lua_tointegerx(L, -1, &ok);
        if (!ok) strata_lua_error(L, "%s: option 'octaves' must be a whole number, got %s", what, luaL_tolstring(L, -1, NULL));
        if (o < 1 || o > STRATA_NOISE_MAX_OCTAVES)
            strata_lua_error(L, "%s: option 'octaves' must be 1 to %d (got %I)", what, STRATA_NOISE_MAX_OCTAVES, (lua_Integer)o);
        s->octaves = (int)o;
        lua_pop(L, 1);
    }
    if (opt_num(L, idx, what, "lacunarity", &d)) {
        if (!(d > 0 && d <= 16)) strata_lua_error(L, "%s: option 'lacunarity' must be > 0 and <= 16 (got %f)", what, d);
        s->lacunarity = (float)d;
    }
    if (opt_num(L, idx, what, "gain", &d)) {
        if (!(d > 0 && d <= 16)) strata_lua_error(L, "%s: option 'gain' must be > 0 and <= 16 (got %f)", what, d);
        s->gain = (float)d;
    }
    if (field(L, idx, "warp") != LUA_TNIL) {
        int w = lua_gettop(L);
        if (lua_type(L, w) != LUA_TTABLE) strata_lua_error(L, "%s: option 'warp' must be a table {noise = spec, amplitude = m}, got %s", what, luaL_typename(L, w));
        lua_pushfstring(L, "%s.warp", what);
        const char *wwhat = lua_tostring(L, -1);
        strata_lua_check_keys(L, w, wwhat, STRATA_KEYS("noise", "amplitude"), 0);
        if (depth + 1 >= DEPTH) strata_lua_error(L, "%s: warps nest more than %d deep", wwhat, STRATA_NOISE_MAX_WARP_DEPTH);
        s->warp_amplitude[0] = s->warp_amplitude[1] = s->warp_amplitude[2] = 1;
        opt_vec3(L, w, wwhat, "amplitude", s->warp_amplitude, 1, 0);
        if (field(L, w, "noise") == LUA_TNIL) strata_lua_error(L, "%s: option 'noise' (the warping noise spec) is required", wwhat);
        lua_pushfstring(L, "%s.noise", wwhat);
        parse_spec(L, -2, lua_tostring(L, -1), specs + 1, depth + 1);
        s->warp = &specs[1];
        lua_settop(L, w);
    }
    lua_pop(L, 1);
    /* the C check is the last word (it names the field too) */
    if (strata_noise_spec_check(strata_lua_ctx(L), s)) strata_lua_error(L, "%s: %s", what, strata_last_error(strata_lua_ctx(L)));
}

/* A spec chain in a userdata left on the stack (so errors cannot leak it). */
static strata_noise_spec *check_spec(lua_State *L, int idx, const char *what) {
    idx = lua_absindex(L, idx);
    strata_noise_spec *specs = lua_newuserdatauv(L, DEPTH * sizeof *specs, 0);
    memset(specs, 0, DEPTH * sizeof *specs);
    parse_spec(L, idx, what, specs, 0);
    return specs;
}

/* Points to sample: a geometry's P, a 3-component Array, or a list of {x, y, z}.
 * May push a userdata holding a copy (left on the stack). */
static const float *check_points(lua_State *L, int idx, const char *what, size_t *n) {
    lgeo *u = luaL_testudata(L, idx, STRATA_MESH_MT);
    if (!u) u = luaL_testudata(L, idx, STRATA_POINTS_MT);
    if (!u) u = luaL_testudata(L, idx, STRATA_CURVE_MT);
    if (u) {
        if (!u->g) strata_lua_error(L, "%s: released geometry", what);
        *n = u->g->npoints;
        return strata_geo_P(u->g);
    }
    larray *a = luaL_testudata(L, idx, STRATA_ARRAY_MT);
    if (a) {
        if (!a->buf) strata_lua_error(L, "%s: released strata.Array", what);
        if (a->comps != 3) strata_lua_error(L, "%s: the Array must hold vec3 positions (it has %d components)", what, a->comps);
        *n = a->n;
        if (a->type == STRATA_FLOAT) return a->buf->data;
        float *c = lua_newuserdatauv(L, (a->n ? a->n : 1) * 3 * sizeof *c, 0);
        for (size_t i = 0; i < 3 * a->n; i++) c[i] = (float)((const int32_t *)a->buf->data)[i];
        return c;
    }
    if (lua_type(L, idx) == LUA_TTABLE) {
        size_t m = (size_t)lua_rawlen(L, idx);
        float *c = lua_newuserdatauv(L, (m ? m : 1) * 3 * sizeof *c, 0);
        for (size_t i = 0; i < m; i++) {
            if (lua_rawgeti(L, idx, (lua_Integer)i + 1) != LUA_TTABLE || lua_rawlen(L, -1) != 3)
                strata_lua_error(L, "%s: point %d must be {x, y, z}", what, (int)i + 1);
            for (int k = 0; k < 3; k++) {
                if (lua_rawgeti(L, -1, k + 1) != LUA_TNUMBER) strata_lua_error(L, "%s: point %d must be {x, y, z} numbers", what, (int)i + 1);
                c[3 * i + k] = (float)lua_tonumber(L, -1);
                lua_pop(L, 1);
            }
            lua_pop(L, 1);
        }
        *n = m;
        return c;
    }
    return (const float *)(intptr_t)strata_lua_error(L, "%s: points must be a geometry, a vec3 Array or a list of {x, y, z}, got %s", what,
                                                     luaL_typename(L, idx));
}

/* S.noise.sample(spec, points) -> Array */
static int l_sample(lua_State *L) {
    lua_settop(L, 2);
    strata_noise_spec *s = check_spec(L, 1, "noise");
    size_t n = 0;
    const float *P = check_points(L, 2, "noise.sample", &n);
    strata_context *ctx = strata_lua_ctx(L);
    size_t bytes;
    if (strata_mul_overflow(n, sizeof(float), &bytes) || bytes > strata_context_memory_cap(ctx))
        strata_lua_error(L, "noise.sample: %d values are more than the memory cap", (int)n);
    strata_buffer *b = strata_buffer_new(bytes ? bytes : 4);
    if (!b) strata_lua_error(L, "noise.sample: out of memory");
    if (strata_noise_eval(ctx, s, P, n, b->data)) { strata_buffer_release(b); return strata_lua_raise(L); }
    strata_lua_push_array(L, b, n, 1, STRATA_FLOAT);
    return 1;
}

/* S.noise.value(spec, x, y, z) -> number */
static int l_value(lua_State *L) {
    lua_settop(L, 4);
    float p[3];
    for (int k = 0; k < 3; k++) p[k] = (float)luaL_checknumber(L, 2 + k);
    strata_noise_spec *s = check_spec(L, 1, "noise");
    lua_pushnumber(L, strata_noise_eval1(s, p[0], p[1], p[2]));
    return 1;
}

/* S.noise.range(spec) -> lo, hi */
static int l_range(lua_State *L) {
    lua_settop(L, 1);
    strata_noise_spec *s = check_spec(L, 1, "noise");
    float lo, hi;
    strata_noise_range(s, &lo, &hi);
    lua_pushnumber(L, lo);
    lua_pushnumber(L, hi);
    return 2;
}

/* geo:displace{along, mask, layers} -> geo, {min, max, moved} */
static int l_displace(lua_State *L) {
    strata_geo *g = strata_lua_check_geo(L, 1);
    lua_settop(L, 2);
    if (lua_type(L, 2) != LUA_TTABLE) strata_lua_error(L, "displace: expects an options table {layers = {...}}, got %s", luaL_typename(L, 2));
    strata_lua_check_keys(L, 2, "displace", STRATA_KEYS("along", "mask", "layers"), 0);
    strata_context *ctx = strata_lua_ctx(L);

    /* layers */
    if (field(L, 2, "layers") != LUA_TTABLE)
        strata_lua_error(L, "displace: option 'layers' (a list of {noise = spec, amplitude = m}) is required, got %s", luaL_typename(L, -1));
    int li = lua_gettop(L);
    size_t nl = (size_t)lua_rawlen(L, li);
    if (nl == 0 || nl > MAX_LAYERS) strata_lua_error(L, "displace: option 'layers' must list 1 to %d layers (got %d)", MAX_LAYERS, (int)nl);
    strata_displace_layer *layers = lua_newuserdatauv(L, nl * sizeof *layers, 0);
    strata_noise_spec *specs = lua_newuserdatauv(L, nl * DEPTH * sizeof *specs, 0);
    memset(specs, 0, nl * DEPTH * sizeof *specs);
    for (size_t l = 0; l < nl; l++) {
        lua_pushfstring(L, "displace: layers[%d]", (int)l + 1);
        const char *lwhat = lua_tostring(L, -1);
        int e = lua_gettop(L) + 1;
        if (lua_rawgeti(L, li, (lua_Integer)l + 1) != LUA_TTABLE)
            strata_lua_error(L, "%s must be a table {noise = spec, amplitude = m}, got %s", lwhat, luaL_typename(L, -1));
        strata_lua_check_keys(L, e, lwhat, STRATA_KEYS("noise", "amplitude", "invert", "offset"), 0);
        if (field(L, e, "noise") == LUA_TNIL) strata_lua_error(L, "%s: option 'noise' (a noise spec) is required", lwhat);
        lua_pushfstring(L, "%s.noise", lwhat);
        parse_spec(L, -2, lua_tostring(L, -1), specs + l * DEPTH, 0);
        lua_pop(L, 2);
        double amp = 1, off = 0;
        opt_num(L, e, lwhat, "amplitude", &amp);
        opt_num(L, e, lwhat, "offset", &off);
        if (!isfinite(amp) || !isfinite((float)amp)) strata_lua_error(L, "%s: option 'amplitude' must be finite (got %f)", lwhat, amp);
        if (!isfinite(off) || !isfinite((float)off)) strata_lua_error(L, "%s: option 'offset' must be finite (got %f)", lwhat, off);
        int invert = 0;
        int t = field(L, e, "invert");
        if (t == LUA_TBOOLEAN) invert = lua_toboolean(L, -1);
        else if (t != LUA_TNIL) strata_lua_error(L, "%s: option 'invert' must be a boolean, got %s", lwhat, luaL_typename(L, -1));
        lua_pop(L, 1);
        layers[l].noise = specs + l * DEPTH;
        layers[l].amplitude = (float)amp;
        layers[l].invert = invert;
        layers[l].offset = (float)off;
        lua_settop(L, e - 2); /* drop the layer and its label */
    }

    /* direction */
    float dir[3];
    int use_dir = 0;
    int t = field(L, 2, "along");
    if (t == LUA_TTABLE) {
        lua_pop(L, 1);
        opt_vec3(L, 2, "displace", "along", dir, 0, 0);
        if (dir[0] == 0 && dir[1] == 0 && dir[2] == 0) strata_lua_error(L, "displace: option 'along' must not be the zero vector");
        use_dir = 1;
    } else {
        if (t == LUA_TSTRING && strcmp(lua_tostring(L, -1), "N") != 0)
            strata_lua_error(L, "displace: option 'along' must be \"N\" or a direction {x, y, z} (got '%s')", lua_tostring(L, -1));
        if (t != LUA_TSTRING && t != LUA_TNIL)
            strata_lua_error(L, "displace: option 'along' must be \"N\" or a direction {x, y, z}, got %s", luaL_typename(L, -1));
        lua_pop(L, 1);
    }

    /* mask: an Array or a point attribute name, one value per point */
    const float *mask = NULL;
    t = field(L, 2, "mask");
    if (t == LUA_TSTRING) {
        const char *name = lua_tostring(L, -1);
        const strata_attr *a = strata_geo_find(g, STRATA_POINT, name);
        if (!a) strata_lua_error(L, "displace: mask attribute '%s' not found (a float point attribute, e.g. from distance_to)", name);
        if (a->components != 1) strata_lua_error(L, "displace: mask attribute '%s' has %d components (needs 1)", name, a->components);
        if (a->type == STRATA_FLOAT) mask = a->data->data;
        else {
            float *m = lua_newuserdatauv(L, (g->npoints ? g->npoints : 1) * sizeof *m, 0);
            for (size_t i = 0; i < g->npoints; i++) m[i] = (float)((const int32_t *)a->data->data)[i];
            mask = m;
        }
    } else if (t != LUA_TNIL) {
        larray *a = luaL_testudata(L, -1, STRATA_ARRAY_MT);
        if (!a || !a->buf) strata_lua_error(L, "displace: option 'mask' must be an Array or a point attribute name, got %s", luaL_typename(L, -1));
        if (a->comps != 1) strata_lua_error(L, "displace: the mask Array has %d components (needs 1)", a->comps);
        if (a->n != g->npoints)
            strata_lua_error(L, "displace: the mask has %d values but the geometry has %d points", (int)a->n, (int)g->npoints);
        if (a->type == STRATA_FLOAT) mask = a->buf->data;
        else {
            float *m = lua_newuserdatauv(L, (a->n ? a->n : 1) * sizeof *m, 0);
            for (size_t i = 0; i < a->n; i++) m[i] = (float)((const int32_t *)a->buf->data)[i];
            mask = m;
        }
    }
    /* (the mask value stays on the stack: it keeps the data alive) */

    strata_geo *c = strata_geo_clone(g);
    if (!c) strata_lua_error(L, "out of memory");
    const float *N = NULL;
    if (!use_dir) {
        const strata_attr *na = strata_geo_find(c, STRATA_POINT, "N");
        if (!na) {
            if (c->nfaces == 0) {
                strata_geo_release(c);
                strata_lua_error(L, "displace: the geometry has no point normals 'N' and no faces to compute them; give along = {x, y, z}");
            }
            if (strata_geo_compute_normals(ctx, c)) { strata_geo_release(c); return strata_lua_raise(L); }
            na = strata_geo_find(c, STRATA_POINT, "N");
        }
        if (!na || na->type != STRATA_FLOAT || na->components != 3) {
            strata_geo_release(c);
            strata_lua_error(L, "displace: point attribute 'N' must be float x 3");
        }
        N = na->data->data;
    }
    float *P = strata_geo_P_write(c);
    if (!P && c->npoints) { strata_geo_release(c); strata_lua_error(L, "out of memory"); }
    strata_displace_opts o = {layers, nl, mask, use_dir ? dir : NULL};
    strata_displace_stats st;
    /* in place: every point reads its own input before writing it */
    if (strata_displace(ctx, P, N, c->npoints, &o, P, &st)) { strata_geo_release(c); return strata_lua_raise(L); }
    if (c->nfaces && st.moved && strata_geo_compute_normals(ctx, c)) { strata_geo_release(c); return strata_lua_raise(L); }
    strata_lua_push_geo(L, c);
    lua_createtable(L, 0, 3);
    lua_pushnumber(L, st.min); lua_setfield(L, -2, "min");
    lua_pushnumber(L, st.max); lua_setfield(L, -2, "max");
    lua_pushinteger(L, (lua_Integer)st.moved); lua_setfield(L, -2, "moved");
    return 2;
}

void strata_lua_open_noise(lua_State *L) {
    static const luaL_Reg fns[] = {{"sample", l_sample}, {"value", l_value}, {"range", l_range}, {NULL, NULL}};
    luaL_newlib(L, fns);
    lua_setfield(L, -2, "noise");
    lua_getfield(L, LUA_REGISTRYINDEX, "strata.geo_methods");
    lua_pushcfunction(L, l_displace);
    lua_setfield(L, -2, "displace");
    lua_pop(L, 1);
}
