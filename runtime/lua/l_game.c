/* The game mesh (report chapter 5): mesh:reduce and the UV operations.
 * Declared, documented and checked in lua/strata/ops_game.lua; options
 * arrive normalised by the registry. */
#include "lua/lstrata.h"
#include "geo/reduce.h"
#include "ray/hausdorff.h"
#include <math.h>
#include <string.h>

/* _reduce(mesh, o) -> mesh, {faces_before, faces_after, points_before,
 * points_after, max_error, passes, stopped_by_error} (the Lua side adds the
 * Hausdorff measure) */
static int l_reduce(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    strata_context *ctx = strata_lua_ctx(L);
    strata_reduce_opts o;
    memset(&o, 0, sizeof o);
    if (strata_lua_has(L, 2, "target")) o.target = (size_t)strata_lua_get_integer(L, 2, "target");
    if (strata_lua_has(L, 2, "ratio")) o.ratio = strata_lua_get_number(L, 2, "ratio");
    o.keep_boundary = strata_lua_get_bool(L, 2, "keep_boundary");
    o.keep_groups = strata_lua_get_bool(L, 2, "keep_groups");
    o.max_error = strata_lua_get_number(L, 2, "max_error");
    if (strata_lua_has(L, 2, "weight")) {
        lua_getfield(L, 2, "weight");
        /* the value (and any converted copy) stays on the stack while reducing */
        o.weight = strata_lua_point_floats(L, lua_gettop(L), g, "mesh:reduce", "weight");
    }
    strata_reduce_report r;
    strata_geo **out = strata_lua_new_geo(L);
    int slot = lua_gettop(L);
    if (strata_mesh_reduce(ctx, g, &o, out, &r)) return strata_lua_raise(L);
    strata_lua_geo_ready(L, slot);
    lua_createtable(L, 0, 12);
    lua_pushinteger(L, (lua_Integer)r.faces_before); lua_setfield(L, -2, "faces_before");
    lua_pushinteger(L, (lua_Integer)r.faces_after); lua_setfield(L, -2, "faces_after");
    lua_pushinteger(L, (lua_Integer)r.points_before); lua_setfield(L, -2, "points_before");
    lua_pushinteger(L, (lua_Integer)r.points_after); lua_setfield(L, -2, "points_after");
    lua_pushnumber(L, r.max_error); lua_setfield(L, -2, "max_error");
    lua_pushinteger(L, r.passes); lua_setfield(L, -2, "passes");
    lua_pushboolean(L, r.stopped_by_error); lua_setfield(L, -2, "stopped_by_error");
    return 2;
}

/* Surface samples for a Hausdorff measure: one per triangle of the larger
 * mesh, at most this many (plus every point of both meshes). */
#define HAUSDORFF_MAX_SAMPLES 2000000

/* _hausdorff(a, b, report) -> report with hausdorff, hausdorff_a_to_b,
 * hausdorff_b_to_a, mean_distance, hausdorff_relative (to a's bounding-box
 * diagonal) set (a new table when report is nil) */
static int l_hausdorff(lua_State *L) {
    strata_geo *a = strata_lua_check_mesh(L, 1), *b = strata_lua_check_mesh(L, 2);
    if (lua_isnoneornil(L, 3)) {
        lua_settop(L, 2);
        lua_createtable(L, 0, 5);
    }
    lua_settop(L, 3);
    size_t n = a->nfaces > b->nfaces ? a->nfaces : b->nfaces;
    strata_hausdorff_report h;
    if (strata_mesh_hausdorff(strata_lua_ctx(L), a, b, n < HAUSDORFF_MAX_SAMPLES ? n : HAUSDORFF_MAX_SAMPLES, &h))
        return strata_lua_raise(L);
    float mn[3], mx[3];
    strata_geo_bounds(a, mn, mx);
    double dx = (double)mx[0] - mn[0], dy = (double)mx[1] - mn[1], dz = (double)mx[2] - mn[2];
    double diag = sqrt(dx * dx + dy * dy + dz * dz);
    lua_pushnumber(L, h.hausdorff); lua_setfield(L, 3, "hausdorff");
    lua_pushnumber(L, h.a_to_b); lua_setfield(L, 3, "hausdorff_a_to_b");
    lua_pushnumber(L, h.b_to_a); lua_setfield(L, 3, "hausdorff_b_to_a");
    lua_pushnumber(L, 0.5 * (h.mean_a_to_b + h.mean_b_to_a)); lua_setfield(L, 3, "mean_distance");
    lua_pushnumber(L, diag > 0 ? h.hausdorff / diag : 0); lua_setfield(L, 3, "hausdorff_relative");
    return 1;
}

void strata_lua_open_game(lua_State *L) {
    static const luaL_Reg fns[] = {{"_reduce", l_reduce}, {"_hausdorff", l_hausdorff}, {NULL, NULL}};
    strata_lua_register(L, fns);
}
