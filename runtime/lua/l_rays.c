/* Projection, stamping and distances with Embree (runtime/ray/stamp.h):
 *   core.stamp(terrain, target_or_list, {blend = 0, mode = "both"}) -> mesh, report
 *   curve:project(surface, {offset = 0})                           -> curve
 *   geo:distance_to(other, {blend = m, mode = "vertical", name = "mask"}) -> geo
 * Values, not mutation: each returns a new object. Warnings (points that
 * missed, overlapping targets) name the recipe line through strata_lua_where. */
#include "lua/lstrata.h"
#include "ray/stamp.h"
#include <math.h>
#include <string.h>

/* Warns "file:line: message" like core.warn does. */
static void warn_here(lua_State *L, const char *message) {
    strata_lua_where(L);
    strata_warn(strata_lua_ctx(L), "%s: %s", lua_tostring(L, -1), message);
    lua_pop(L, 1);
}

static double check_finite(lua_State *L, int idx, const char *what, const char *name, double def) {
    double v = strata_lua_opt_number(L, idx, name, def);
    if (!isfinite(v)) strata_lua_error(L, "%s: option '%s' must be finite", what, name);
    return v;
}

/* stamp(terrain, target_or_list, {blend, mode}) -> mesh, {moved, blended, overlapping, missed_targets} */
static int l_stamp(lua_State *L) {
    strata_geo *terrain = strata_lua_check_mesh(L, 1);
    lua_settop(L, 3); /* the options stay at 3 even when absent (the target array goes above) */
    strata_lua_check_keys(L, 3, "stamp", STRATA_KEYS("blend", "mode"), 0);
    size_t n = 1;
    if (lua_type(L, 2) == LUA_TTABLE) {
        lua_Integer len = luaL_len(L, 2);
        if (len < 0) strata_lua_error(L, "stamp: bad target list");
        n = (size_t)len;
    }
    /* the target array lives in a userdata so an error below cannot leak it */
    const strata_geo **targets = lua_newuserdatauv(L, (n ? n : 1) * sizeof *targets, 0);
    if (lua_type(L, 2) == LUA_TTABLE) {
        for (size_t i = 0; i < n; i++) {
            lua_rawgeti(L, 2, (lua_Integer)i + 1);
            lgeo *u = luaL_testudata(L, -1, STRATA_MESH_MT);
            if (!u || !u->g) strata_lua_error(L, "stamp: target %d must be a strata.Mesh, got %s", (int)i + 1, luaL_typename(L, -1));
            targets[i] = u->g;
            lua_pop(L, 1); /* the list keeps it alive */
        }
    } else {
        lgeo *u = luaL_testudata(L, 2, STRATA_MESH_MT);
        if (!u || !u->g) strata_lua_error(L, "stamp: the target must be a strata.Mesh or a list of them, got %s", luaL_typename(L, 2));
        targets[0] = u->g;
    }
    strata_stamp_opts o = {0.0f, STRATA_STAMP_BOTH};
    double blend = check_finite(L, 3, "stamp", "blend", 0);
    if (blend < 0) strata_lua_error(L, "stamp: blend must be >= 0 (got %f)", blend);
    o.blend_m = (float)blend;
    if (!lua_isnoneornil(L, 3)) {
        lua_getfield(L, 3, "mode");
        if (!lua_isnil(L, -1)) {
            const char *mode = lua_tostring(L, -1);
            if (lua_type(L, -1) != LUA_TSTRING) strata_lua_error(L, "stamp: option 'mode' must be a string");
            if (strcmp(mode, "both") == 0) o.mode = STRATA_STAMP_BOTH;
            else if (strcmp(mode, "down") == 0) o.mode = STRATA_STAMP_DOWN;
            else if (strcmp(mode, "up") == 0) o.mode = STRATA_STAMP_UP;
            else strata_lua_error(L, "stamp: unknown mode '%s' (both, down, up)", mode);
        }
        lua_pop(L, 1);
    }
    strata_geo *out = NULL;
    strata_stamp_report r;
    if (strata_stamp(strata_lua_ctx(L), terrain, targets, n, &o, &out, &r)) return strata_lua_raise(L);
    strata_lua_push_geo(L, out);
    if (r.overlapping > 0) {
        lua_pushfstring(L,
                        "stamp: %I of %I terrain points lie above or below more than one target surface; the nearest "
                        "was used (targets should not overlap in Y)",
                        (lua_Integer)r.overlapping, (lua_Integer)terrain->npoints);
        warn_here(L, lua_tostring(L, -1));
        lua_pop(L, 1);
    }
    lua_createtable(L, 0, 4);
    lua_pushinteger(L, (lua_Integer)r.moved); lua_setfield(L, -2, "moved");
    lua_pushinteger(L, (lua_Integer)r.blended); lua_setfield(L, -2, "blended");
    lua_pushinteger(L, (lua_Integer)r.overlapping); lua_setfield(L, -2, "overlapping");
    lua_pushinteger(L, (lua_Integer)r.missed_targets); lua_setfield(L, -2, "missed_targets");
    return 2;
}

/* curve:project(surface, {offset = dy}) -> curve */
static int l_project(lua_State *L) {
    strata_geo *curve = strata_lua_check_geo(L, 1);
    strata_geo *surface = strata_lua_check_mesh(L, 2);
    lua_settop(L, 3);
    strata_lua_check_keys(L, 3, "project", STRATA_KEYS("offset"), 0);
    float offset = (float)check_finite(L, 3, "project", "offset", 0);
    strata_geo *out = NULL;
    size_t missed = 0;
    if (strata_curve_project(strata_lua_ctx(L), curve, surface, offset, &out, &missed)) return strata_lua_raise(L);
    strata_lua_push_geo(L, out);
    if (missed > 0) {
        lua_pushfstring(L, "project: %I of %I points missed the surface and kept their height", (lua_Integer)missed,
                        (lua_Integer)curve->npoints);
        warn_here(L, lua_tostring(L, -1));
        lua_pop(L, 1);
    }
    return 1;
}

/* geo:distance_to(other, {blend = m, mode = "vertical" | "3d", name = "mask"}) -> geo */
static int l_distance_to(lua_State *L) {
    strata_geo *g = strata_lua_check_geo(L, 1);
    strata_geo *other = strata_lua_check_mesh(L, 2);
    luaL_checktype(L, 3, LUA_TTABLE);
    strata_lua_check_keys(L, 3, "distance_to", STRATA_KEYS("blend", "mode", "name"), 0);
    lua_getfield(L, 3, "blend");
    if (lua_isnil(L, -1)) strata_lua_error(L, "distance_to: option 'blend' (metres) is required");
    lua_pop(L, 1);
    double blend = check_finite(L, 3, "distance_to", "blend", 0);
    if (!(blend > 0)) strata_lua_error(L, "distance_to: blend must be > 0 (got %f)", blend);
    strata_distance_opts o = {(float)blend, STRATA_DISTANCE_VERTICAL, "mask"};
    lua_getfield(L, 3, "mode");
    if (!lua_isnil(L, -1)) {
        if (lua_type(L, -1) != LUA_TSTRING) strata_lua_error(L, "distance_to: option 'mode' must be a string");
        const char *mode = lua_tostring(L, -1);
        if (strcmp(mode, "vertical") == 0) o.mode = STRATA_DISTANCE_VERTICAL;
        else if (strcmp(mode, "3d") == 0) o.mode = STRATA_DISTANCE_3D;
        else strata_lua_error(L, "distance_to: unknown mode '%s' (vertical, 3d)", mode);
    }
    lua_getfield(L, 3, "name");
    if (!lua_isnil(L, -1)) {
        if (lua_type(L, -1) != LUA_TSTRING) strata_lua_error(L, "distance_to: option 'name' must be a string");
        o.name = lua_tostring(L, -1); /* stays alive: the options table holds it */
    }
    strata_geo *out = NULL;
    if (strata_distance_to(strata_lua_ctx(L), g, other, &o, &out)) return strata_lua_raise(L);
    strata_lua_push_geo(L, out);
    return 1;
}

void strata_lua_open_rays(lua_State *L) {
    lua_pushcfunction(L, l_stamp);
    lua_setfield(L, -2, "stamp");
    lua_getfield(L, LUA_REGISTRYINDEX, "strata.geo_methods");
    lua_pushcfunction(L, l_project);
    lua_setfield(L, -2, "project");
    lua_pushcfunction(L, l_distance_to);
    lua_setfield(L, -2, "distance_to");
    lua_pop(L, 1);
}
