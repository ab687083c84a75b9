/* Lua bindings for primitives and OpenSubdiv subdivision (docs/subdivision.md):
 *   S.box{size = {x, y, z} or s, center = {x, y, z}, divisions = n or {nx, ny, nz}} -> mesh
 *   S.sphere{radius = r, center = {...}, segments = n}                           -> mesh
 *   S.torus{major = R, minor = r, center = {...}, segments = n, rings = m}       -> mesh
 *   mesh:subdivide{levels = 2, scheme = "catmark" | "loop" | "bilinear", smooth_uv = false, corner_angle = 30}
 *       -> mesh, {faces, points, corners, levels, scheme, estimate_bytes, refine_s, build_s, dropped}
 * Every option is checked here with a message naming it and the value given;
 * an explicit 0 is refused (the C zero-means-default rule is for C callers). */
#include "lua/lstrata.h"
#include "bridge/subdiv.h"
#include "geo/primitives.h"
#include <math.h>
#include <string.h>

/* 1 when the table at idx has field name set (not nil). */
static int has_field(lua_State *L, int idx, const char *name) {
    if (lua_isnoneornil(L, idx)) return 0;
    lua_getfield(L, idx, name);
    int r = !lua_isnil(L, -1);
    lua_pop(L, 1);
    return r;
}

/* A length option (number > 0, finite); def when absent. */
static float opt_length(lua_State *L, int idx, const char *what, const char *name, double def) {
    int given = has_field(L, idx, name);
    double v = strata_lua_opt_number(L, idx, name, def);
    if (given && !(isfinite(v) && v > 0))
        strata_lua_error(L, "%s: %s must be a finite number of metres > 0, got %f", what, name, v);
    if (given && v > 1e30) strata_lua_error(L, "%s: %s %f is out of range", what, name, v);
    return (float)v;
}

/* {x, y, z} or one number for all three; every value finite (and > 0 when positive). */
static void opt_vec3(lua_State *L, int idx, const char *what, const char *name, float out[3], double def,
                     int positive) {
    double v[3] = {def, def, def};
    strata_lua_opt_vec(L, idx, name, v, 3);
    for (int j = 0; j < 3; j++) {
        int ok = isfinite(v[j]) && fabs(v[j]) < 1e30 && (!positive || v[j] > 0);
        if (!ok)
            strata_lua_error(L, "%s: %s must be %s (a number or {x, y, z}), got {%f, %f, %f}", what, name,
                             positive ? "finite and > 0" : "finite", v[0], v[1], v[2]);
        out[j] = (float)v[j];
    }
}

/* A count option: a whole number in lo..STRATA_PRIM_MAX_DIVISIONS. */
static int check_count(lua_State *L, const char *what, const char *name, double v, int lo) {
    if (!(v == floor(v)) || v < lo || v > STRATA_PRIM_MAX_DIVISIONS)
        strata_lua_error(L, "%s: %s must be a whole number from %d to %d, got %f", what, name, lo,
                         STRATA_PRIM_MAX_DIVISIONS, v);
    return (int)v;
}

static int opt_count(lua_State *L, int idx, const char *what, const char *name, int def, int lo) {
    double v = strata_lua_opt_number(L, idx, name, def);
    return check_count(L, what, name, v, lo);
}

/* S.box{size, center, divisions} */
static int l_box(lua_State *L) {
    lua_settop(L, 1);
    strata_lua_check_keys(L, 1, "box", STRATA_KEYS("size", "center", "divisions"), 0);
    strata_box_opts o;
    memset(&o, 0, sizeof o);
    opt_vec3(L, 1, "box", "size", o.size, 1, 1);
    opt_vec3(L, 1, "box", "center", o.center, 0, 0);
    double d[3] = {1, 1, 1};
    strata_lua_opt_vec(L, 1, "divisions", d, 3);
    static const char *const names[3] = {"divisions[1] (x)", "divisions[2] (y)", "divisions[3] (z)"};
    for (int j = 0; j < 3; j++) o.divisions[j] = check_count(L, "box", names[j], d[j], 1);
    strata_geo *g = NULL;
    if (strata_box(strata_lua_ctx(L), &o, &g)) return strata_lua_raise(L);
    strata_lua_push_geo(L, g);
    return 1;
}

/* S.sphere{radius, center, segments} */
static int l_sphere(lua_State *L) {
    lua_settop(L, 1);
    strata_lua_check_keys(L, 1, "sphere", STRATA_KEYS("radius", "center", "segments"), 0);
    strata_sphere_opts o;
    memset(&o, 0, sizeof o);
    o.radius = opt_length(L, 1, "sphere", "radius", 1);
    opt_vec3(L, 1, "sphere", "center", o.center, 0, 0);
    o.segments = opt_count(L, 1, "sphere", "segments", 8, 1);
    strata_geo *g = NULL;
    if (strata_sphere(strata_lua_ctx(L), &o, &g)) return strata_lua_raise(L);
    strata_lua_push_geo(L, g);
    return 1;
}

/* S.torus{major, minor, center, segments, rings} */
static int l_torus(lua_State *L) {
    lua_settop(L, 1);
    strata_lua_check_keys(L, 1, "torus", STRATA_KEYS("major", "minor", "center", "segments", "rings"), 0);
    strata_torus_opts o;
    memset(&o, 0, sizeof o);
    o.major = opt_length(L, 1, "torus", "major", 1);
    o.minor = opt_length(L, 1, "torus", "minor", o.major / 4);
    if (!(o.minor < o.major))
        strata_lua_error(L, "torus: minor (%f) must be less than major (%f)", (double)o.minor, (double)o.major);
    opt_vec3(L, 1, "torus", "center", o.center, 0, 0);
    o.segments = opt_count(L, 1, "torus", "segments", 32, 3);
    o.rings = opt_count(L, 1, "torus", "rings", 16, 3);
    strata_geo *g = NULL;
    if (strata_torus(strata_lua_ctx(L), &o, &g)) return strata_lua_raise(L);
    strata_lua_push_geo(L, g);
    return 1;
}

/* mesh:subdivide{levels, scheme, smooth_uv} */
static int l_subdivide(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    lua_settop(L, 2);
    strata_lua_check_keys(L, 2, "subdivide", STRATA_KEYS("levels", "scheme", "smooth_uv", "corner_angle"), 0);
    strata_subdiv_opts o;
    memset(&o, 0, sizeof o);
    double levels = strata_lua_opt_number(L, 2, "levels", 1);
    if (!(levels == floor(levels)) || levels < 1 || levels > STRATA_SUBDIV_MAX_LEVELS)
        strata_lua_error(L, "subdivide: levels must be a whole number from 1 to %d, got %f", STRATA_SUBDIV_MAX_LEVELS,
                         levels);
    o.levels = (int)levels;
    if (has_field(L, 2, "scheme")) {
        lua_getfield(L, 2, "scheme");
        if (lua_type(L, -1) != LUA_TSTRING)
            strata_lua_error(L, "subdivide: scheme must be a string (\"catmark\", \"loop\" or \"bilinear\"), got %s",
                             luaL_typename(L, -1));
        const char *name = lua_tostring(L, -1);
        if (strata_subdiv_scheme_parse(name, &o.scheme))
            strata_lua_error(L, "subdivide: unknown scheme '%s' (known: catmark, loop, bilinear)", name);
        lua_pop(L, 1);
    }
    o.smooth_uv = strata_lua_opt_bool(L, 2, "smooth_uv", 0);
    double ca = strata_lua_opt_number(L, 2, "corner_angle", 30);
    if (!(ca > 0 && ca <= 180))
        strata_lua_error(L, "subdivide: corner_angle must be more than 0 and at most 180 degrees, got %f", ca);
    o.corner_angle = ca;
    strata_geo *out = NULL;
    strata_subdiv_report r;
    if (strata_subdivide(strata_lua_ctx(L), g, &o, &out, &r)) return strata_lua_raise(L);
    strata_lua_push_geo(L, out);
    lua_createtable(L, 0, 9);
    lua_pushinteger(L, (lua_Integer)r.estimate.faces); lua_setfield(L, -2, "faces");
    lua_pushinteger(L, (lua_Integer)r.estimate.points); lua_setfield(L, -2, "points");
    lua_pushinteger(L, (lua_Integer)r.estimate.corners); lua_setfield(L, -2, "corners");
    lua_pushinteger(L, o.levels); lua_setfield(L, -2, "levels");
    lua_pushstring(L, strata_subdiv_scheme_name(o.scheme)); lua_setfield(L, -2, "scheme");
    lua_pushnumber(L, r.estimate.bytes); lua_setfield(L, -2, "estimate_bytes");
    lua_pushnumber(L, r.refine_s); lua_setfield(L, -2, "refine_s");
    lua_pushnumber(L, r.build_s); lua_setfield(L, -2, "build_s");
    lua_pushinteger(L, r.dropped); lua_setfield(L, -2, "dropped");
    return 2;
}

void strata_lua_open_detail(lua_State *L) {
    lua_pushcfunction(L, l_box);
    lua_setfield(L, -2, "box");
    lua_pushcfunction(L, l_sphere);
    lua_setfield(L, -2, "sphere");
    lua_pushcfunction(L, l_torus);
    lua_setfield(L, -2, "torus");
    lua_getfield(L, LUA_REGISTRYINDEX, "strata.geo_methods");
    lua_pushcfunction(L, l_subdivide);
    lua_setfield(L, -2, "subdivide");
    lua_pop(L, 1);
}
