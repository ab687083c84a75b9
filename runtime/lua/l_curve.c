/* Curves, profiles and sweeps: curve:smooth, curve:resample, curve:sweep,
 * curve:length (methods shared through the registry table
 * "strata.geo_methods") and strata.core.profile_flat / profile_u /
 * profile_circle / profile_arch. Every call returns a new object. */
#include "lua/lstrata.h"
#include "geo/curve.h"
#include <math.h>
#include <string.h>

/* The curve at idx; anything else (a mesh, points, a number) is an error that
 * names the method: "sweep: expected a strata.Curve, got strata.Mesh". */
static strata_geo *check_curve(lua_State *L, int idx, const char *what) {
    lgeo *u = luaL_testudata(L, idx, STRATA_CURVE_MT);
    if (!u) {
        const char *got = luaL_typename(L, idx);
        if (lua_getmetatable(L, idx)) {
            if (lua_getfield(L, -1, "__name") == LUA_TSTRING) got = lua_tostring(L, -1);
            /* the name stays referenced by the metatable while we format */
        }
        strata_lua_error(L, "%s: expected a strata.Curve, got %s", what, got);
    }
    if (!u->g) strata_lua_error(L, "%s: released strata.Curve", what);
    return u->g;
}

/* A number option that must be finite (and, when positive, > 0). */
static double opt_finite(lua_State *L, int idx, const char *what, const char *name, double def, int positive) {
    double v = strata_lua_opt_number(L, idx, name, def);
    if (!isfinite(v) || (positive && !(v > 0)))
        strata_lua_error(L, "%s: '%s' must be %s (got %f)", what, name, positive ? "a positive number" : "finite", v);
    return v;
}

/* curve:smooth{method = "catmull-rom" | "bezier", segments = 8} */
static int l_smooth(lua_State *L) {
    strata_geo *c = check_curve(L, 1, "smooth");
    strata_lua_check_keys(L, 2, "smooth", STRATA_KEYS("method", "segments"), 0);
    strata_smooth_opts o = {STRATA_SMOOTH_CATMULL_ROM, 8};
    if (!lua_isnoneornil(L, 2)) {
        int t = lua_getfield(L, 2, "method");
        if (t == LUA_TSTRING) {
            const char *m = lua_tostring(L, -1);
            if (strcmp(m, "catmull-rom") == 0) o.method = STRATA_SMOOTH_CATMULL_ROM;
            else if (strcmp(m, "bezier") == 0) o.method = STRATA_SMOOTH_BEZIER;
            else strata_lua_error(L, "smooth: unknown method '%s' (catmull-rom, bezier)", m);
        } else if (t != LUA_TNIL) strata_lua_error(L, "smooth: 'method' must be a string, got %s", luaL_typename(L, -1));
        lua_pop(L, 1);
    }
    o.segments = strata_lua_opt_integer(L, 2, "segments", 8);
    if (o.segments < 1 || o.segments > 1024) strata_lua_error(L, "smooth: segments must be 1 to 1024 (got %d)", o.segments);
    strata_geo *r = NULL;
    if (strata_curve_smooth(strata_lua_ctx(L), c, &o, &r)) return strata_lua_raise(L);
    strata_lua_push_geo(L, r);
    return 1;
}

/* curve:resample{spacing = metres} */
static int l_resample(lua_State *L) {
    strata_geo *c = check_curve(L, 1, "resample");
    luaL_checktype(L, 2, LUA_TTABLE);
    strata_lua_check_keys(L, 2, "resample", STRATA_KEYS("spacing"), 0);
    lua_getfield(L, 2, "spacing");
    if (lua_isnil(L, -1)) strata_lua_error(L, "resample: 'spacing' (metres) is required");
    lua_pop(L, 1);
    double spacing = opt_finite(L, 2, "resample", "spacing", 1, 1);
    strata_geo *r = NULL;
    if (strata_curve_resample(strata_lua_ctx(L), c, spacing, &r)) return strata_lua_raise(L);
    strata_lua_push_geo(L, r);
    return 1;
}

/* curve:sweep(profile [, {caps = false}]) -> strata.Mesh */
static int l_sweep(lua_State *L) {
    strata_geo *path = check_curve(L, 1, "sweep");
    strata_geo *profile = check_curve(L, 2, "sweep: profile");
    strata_lua_check_keys(L, 3, "sweep", STRATA_KEYS("caps"), 0);
    strata_sweep_opts o = {strata_lua_opt_bool(L, 3, "caps", 0)};
    strata_geo *r = NULL;
    if (strata_curve_sweep(strata_lua_ctx(L), path, profile, &o, &r)) return strata_lua_raise(L);
    strata_lua_push_geo(L, r);
    return 1;
}

/* curve:length() -> metres */
static int l_length(lua_State *L) {
    double len = 0;
    if (strata_curve_length(strata_lua_ctx(L), check_curve(L, 1, "length"), &len)) return strata_lua_raise(L);
    lua_pushnumber(L, len);
    return 1;
}

/* separate from the call that fills g: C does not order the evaluation of
 * arguments, so push_result(L, f(&g), g) could read g before f wrote it */
static int push_result(lua_State *L, strata_status s, strata_geo **g) {
    if (s) return strata_lua_raise(L);
    strata_lua_push_geo(L, *g);
    return 1;
}

/* profile_flat{width = 10, segments = 1} */
static int l_profile_flat(lua_State *L) {
    strata_lua_check_keys(L, 1, "profile_flat", STRATA_KEYS("width", "segments"), 0);
    double w = opt_finite(L, 1, "profile_flat", "width", 10, 1);
    int segs = strata_lua_opt_integer(L, 1, "segments", 1);
    strata_geo *g = NULL;
    return push_result(L, strata_profile_flat(strata_lua_ctx(L), w, segs < 1 ? -1 : segs, &g), &g);
}

/* profile_u{width = 10, bank_height = 2, bank_width = 3} */
static int l_profile_u(lua_State *L) {
    strata_lua_check_keys(L, 1, "profile_u", STRATA_KEYS("width", "bank_height", "bank_width"), 0);
    double w = opt_finite(L, 1, "profile_u", "width", 10, 1);
    double bh = opt_finite(L, 1, "profile_u", "bank_height", 2, 1);
    double bw = opt_finite(L, 1, "profile_u", "bank_width", 3, 1);
    strata_geo *g = NULL;
    return push_result(L, strata_profile_u(strata_lua_ctx(L), w, bh, bw, &g), &g);
}

/* profile_circle{radius = 1, segments = 16} */
static int l_profile_circle(lua_State *L) {
    strata_lua_check_keys(L, 1, "profile_circle", STRATA_KEYS("radius", "segments"), 0);
    double r = opt_finite(L, 1, "profile_circle", "radius", 1, 1);
    int segs = strata_lua_opt_integer(L, 1, "segments", 16);
    strata_geo *g = NULL;
    return push_result(L, strata_profile_circle(strata_lua_ctx(L), r, segs, &g), &g);
}

/* profile_arch{width = 10, height = 6, thickness = 1, segments = 16} */
static int l_profile_arch(lua_State *L) {
    strata_lua_check_keys(L, 1, "profile_arch", STRATA_KEYS("width", "height", "thickness", "segments"), 0);
    double w = opt_finite(L, 1, "profile_arch", "width", 10, 1);
    double h = opt_finite(L, 1, "profile_arch", "height", 6, 1);
    double t = opt_finite(L, 1, "profile_arch", "thickness", 1, 1);
    int segs = strata_lua_opt_integer(L, 1, "segments", 16);
    strata_geo *g = NULL;
    return push_result(L, strata_profile_arch(strata_lua_ctx(L), w, h, t, segs, &g), &g);
}

void strata_lua_open_curve(lua_State *L) {
    static const luaL_Reg fns[] = {
        {"profile_flat", l_profile_flat}, {"profile_u", l_profile_u},
        {"profile_circle", l_profile_circle}, {"profile_arch", l_profile_arch}, {NULL, NULL}};
    static const luaL_Reg methods[] = {
        {"smooth", l_smooth}, {"resample", l_resample}, {"sweep", l_sweep}, {"length", l_length}, {NULL, NULL}};
    luaL_setfuncs(L, fns, 0); /* into the strata.core table on top */
    lua_getfield(L, LUA_REGISTRYINDEX, "strata.geo_methods");
    luaL_setfuncs(L, methods, 0);
    lua_pop(L, 1);
}
