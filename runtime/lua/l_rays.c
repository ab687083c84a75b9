/* Lua bindings for projection, stamping and distances with Embree
 * (runtime/ray/stamp.h): S.stamp, geometry:project, geometry:distance_to.
 * Their arguments and options are declared, documented and checked in
 * lua/strata/ops_rays.lua; these functions receive flat, checked values (the
 * targets arrive as a plain list of meshes) and never default or re-check an
 * option. Each returns a new object, made userdata first (lstrata.h).
 * Warnings (points that missed, overlapping targets) name the recipe line. */
#include "lua/lstrata.h"
#include "ray/stamp.h"
#include <string.h>

/* Warns "file:line: message" like core.warn does. */
static void warn_here(lua_State *L, const char *message) {
    strata_lua_where(L);
    strata_warn(strata_lua_ctx(L), "%s: %s", lua_tostring(L, -1), message);
    lua_pop(L, 1);
}

/* The geometry at idx, already type-checked by the registry; a <close>d one
 * still has its type, so check its slot. */
static strata_geo *live(lua_State *L, int idx, const char *op, const char *what) {
    lgeo *u = lua_touserdata(L, idx);
    if (!u || !u->g) strata_lua_error(L, "%s: %s has been released", op, what);
    return u->g;
}

/* S.stamp(terrain, targets, o) -> mesh, {moved, blended, overlapping, missed_targets} */
static int l_stamp(lua_State *L) {
    strata_geo *terrain = live(L, 1, "S.stamp", "the terrain");
    size_t n = (size_t)lua_rawlen(L, 2); /* the registry's plain list of meshes */
    /* the target array lives in a userdata so an error below cannot leak it */
    const strata_geo **targets = lua_newuserdatauv(L, (n ? n : 1) * sizeof *targets, 0);
    for (size_t i = 0; i < n; i++) {
        lua_rawgeti(L, 2, (lua_Integer)i + 1);
        lgeo *u = lua_touserdata(L, -1);
        if (!u || !u->g) strata_lua_error(L, "S.stamp: target %d has been released", (int)i + 1);
        targets[i] = u->g;
        lua_pop(L, 1); /* the list keeps it alive */
    }
    strata_stamp_opts o = {(float)strata_lua_get_number(L, 3, "blend"), STRATA_STAMP_BOTH};
    const char *mode = strata_lua_get_string(L, 3, "mode");
    if (mode && strcmp(mode, "both") == 0) o.mode = STRATA_STAMP_BOTH;
    else if (mode && strcmp(mode, "down") == 0) o.mode = STRATA_STAMP_DOWN;
    else if (mode && strcmp(mode, "up") == 0) o.mode = STRATA_STAMP_UP;
    else return strata_lua_error(L, "internal: S.stamp mode");
    strata_stamp_report r;
    strata_geo **out = strata_lua_new_geo(L);
    if (strata_stamp(strata_lua_ctx(L), terrain, targets, n, &o, out, &r)) return strata_lua_raise(L);
    if (r.overlapping > 0) {
        lua_pushfstring(L,
                        "S.stamp: %I of %I terrain points lie above or below more than one target surface; the nearest "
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

/* geometry:project(surface, o) -> geometry of the same kind */
static int l_project(lua_State *L) {
    strata_geo *g = live(L, 1, "geometry:project", "the geometry");
    strata_geo *surface = live(L, 2, "geometry:project", "the surface");
    float offset = (float)strata_lua_get_number(L, 3, "offset");
    size_t missed = 0;
    strata_geo **out = strata_lua_new_geo(L);
    if (strata_curve_project(strata_lua_ctx(L), g, surface, offset, out, &missed)) return strata_lua_raise(L);
    strata_lua_geo_ready(L, -1);
    if (missed > 0) {
        lua_pushfstring(L, "geometry:project: %I of %I points missed the surface and kept their height",
                        (lua_Integer)missed, (lua_Integer)g->npoints);
        warn_here(L, lua_tostring(L, -1));
        lua_pop(L, 1);
    }
    return 1;
}

/* geometry:distance_to(other, o) -> geometry of the same kind */
static int l_distance_to(lua_State *L) {
    strata_geo *g = live(L, 1, "geometry:distance_to", "the geometry");
    strata_geo *other = live(L, 2, "geometry:distance_to", "the other mesh");
    strata_distance_opts o = {(float)strata_lua_get_number(L, 3, "blend"), STRATA_DISTANCE_VERTICAL, NULL};
    const char *mode = strata_lua_get_string(L, 3, "mode");
    if (mode && strcmp(mode, "vertical") == 0) o.mode = STRATA_DISTANCE_VERTICAL;
    else if (mode && strcmp(mode, "3d") == 0) o.mode = STRATA_DISTANCE_3D;
    else return strata_lua_error(L, "internal: geometry:distance_to mode");
    o.name = strata_lua_get_string(L, 3, "name"); /* stays alive: the options table holds it */
    strata_geo **out = strata_lua_new_geo(L);
    if (strata_distance_to(strata_lua_ctx(L), g, other, &o, out)) return strata_lua_raise(L);
    strata_lua_geo_ready(L, -1);
    return 1;
}

void strata_lua_open_rays(lua_State *L) {
    static const luaL_Reg fns[] = {
        {"S.stamp", l_stamp},
        {"Geometry.project", l_project},
        {"Geometry.distance_to", l_distance_to},
        {NULL, NULL}};
    strata_lua_register(L, fns);
}
