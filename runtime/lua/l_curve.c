/* Lua bindings for curves, profiles and sweeps (runtime/geo/curve.h):
 * curve:length, curve:smooth, curve:resample, curve:sweep and
 * S.profile.flat / u / circle / arch. Their options are declared, documented
 * and checked in lua/strata/ops_curve.lua; these functions receive the
 * registry's normalised table and never default or re-check an option.
 * Every call returns a new object, made userdata first (lstrata.h). */
#include "lua/lstrata.h"
#include "geo/curve.h"
#include <string.h>

/* The geometry at idx, already type-checked by the registry; a <close>d or
 * otherwise released one is still a strata.Curve by type, so check its slot. */
static strata_geo *live(lua_State *L, int idx, const char *op, const char *what) {
    lgeo *u = lua_touserdata(L, idx);
    if (!u || !u->g) strata_lua_error(L, "%s: %s has been released", op, what);
    return u->g;
}

/* curve:length() -> metres */
static int l_length(lua_State *L) {
    double len = 0;
    if (strata_curve_length(strata_lua_ctx(L), live(L, 1, "curve:length", "the curve"), &len))
        return strata_lua_raise(L);
    lua_pushnumber(L, len);
    return 1;
}

/* curve:smooth(o) -> curve */
static int l_smooth(lua_State *L) {
    strata_geo *c = live(L, 1, "curve:smooth", "the curve");
    strata_smooth_opts o;
    memset(&o, 0, sizeof o);
    const char *m = strata_lua_get_string(L, 2, "method");
    if (m && strcmp(m, "catmull-rom") == 0) o.method = STRATA_SMOOTH_CATMULL_ROM;
    else if (m && strcmp(m, "bezier") == 0) o.method = STRATA_SMOOTH_BEZIER;
    else return strata_lua_error(L, "internal: curve:smooth method");
    o.segments = (int)strata_lua_get_integer(L, 2, "segments");
    strata_geo **out = strata_lua_new_geo(L);
    if (strata_curve_smooth(strata_lua_ctx(L), c, &o, out)) return strata_lua_raise(L);
    strata_lua_geo_ready(L, -1);
    return 1;
}

/* curve:resample(o) -> curve */
static int l_resample(lua_State *L) {
    strata_geo *c = live(L, 1, "curve:resample", "the curve");
    double spacing = strata_lua_get_number(L, 2, "spacing");
    strata_geo **out = strata_lua_new_geo(L);
    if (strata_curve_resample(strata_lua_ctx(L), c, spacing, out)) return strata_lua_raise(L);
    strata_lua_geo_ready(L, -1);
    return 1;
}

/* curve:sweep(profile, o) -> mesh */
static int l_sweep(lua_State *L) {
    strata_geo *path = live(L, 1, "curve:sweep", "the path");
    strata_geo *profile = live(L, 2, "curve:sweep", "the profile");
    strata_sweep_opts o = {strata_lua_get_bool(L, 3, "caps")};
    strata_geo **out = strata_lua_new_geo(L);
    if (strata_curve_sweep(strata_lua_ctx(L), path, profile, &o, out)) return strata_lua_raise(L);
    return 1; /* a mesh: new_geo's metatable already is strata.Mesh */
}

/* S.profile.*: a curve; the slot's metatable becomes strata.Curve once filled */
static int profile_done(lua_State *L, strata_status s) {
    if (s) return strata_lua_raise(L);
    strata_lua_geo_ready(L, -1);
    return 1;
}

static int l_profile_flat(lua_State *L) {
    double w = strata_lua_get_number(L, 1, "width");
    int segs = (int)strata_lua_get_integer(L, 1, "segments");
    strata_geo **out = strata_lua_new_geo(L);
    return profile_done(L, strata_profile_flat(strata_lua_ctx(L), w, segs, out));
}

static int l_profile_u(lua_State *L) {
    double w = strata_lua_get_number(L, 1, "width");
    double bh = strata_lua_get_number(L, 1, "bank_height");
    double bw = strata_lua_get_number(L, 1, "bank_width");
    strata_geo **out = strata_lua_new_geo(L);
    return profile_done(L, strata_profile_u(strata_lua_ctx(L), w, bh, bw, out));
}

static int l_profile_circle(lua_State *L) {
    double r = strata_lua_get_number(L, 1, "radius");
    int segs = (int)strata_lua_get_integer(L, 1, "segments");
    strata_geo **out = strata_lua_new_geo(L);
    return profile_done(L, strata_profile_circle(strata_lua_ctx(L), r, segs, out));
}

static int l_profile_arch(lua_State *L) {
    double w = strata_lua_get_number(L, 1, "width");
    double h = strata_lua_get_number(L, 1, "height");
    double t = strata_lua_get_number(L, 1, "thickness");
    int segs = (int)strata_lua_get_integer(L, 1, "segments");
    strata_geo **out = strata_lua_new_geo(L);
    return profile_done(L, strata_profile_arch(strata_lua_ctx(L), w, h, t, segs, out));
}

void strata_lua_open_curve(lua_State *L) {
    static const luaL_Reg fns[] = {
        {"Curve.length", l_length},
        {"Curve.smooth", l_smooth},
        {"Curve.resample", l_resample},
        {"Curve.sweep", l_sweep},
        {"S.profile.flat", l_profile_flat},
        {"S.profile.u", l_profile_u},
        {"S.profile.circle", l_profile_circle},
        {"S.profile.arch", l_profile_arch},
        {NULL, NULL}};
    strata_lua_register(L, fns);
}
