/* Regional carving's C helpers (runtime/geo/carve.c), for S.carve in
 * lua/strata/ops_carve.lua, which finds the regions, builds their volumes
 * with the volume ops and stitches them in with these. */
#include "lua/lstrata.h"
#include "geo/carve.h"
#include <string.h>

#define HGRID_MT "strata.carve.grid"

static int hgrid_gc(lua_State *L) {
    strata_hgrid *g = luaL_checkudata(L, 1, HGRID_MT);
    strata_hgrid_free(g);
    return 0;
}

/* _carve_grid(mesh) -> grid, {x lines}, {z lines} | nil, message (not a grid: S.carve falls back) */
static int l_carve_grid(lua_State *L) {
    strata_geo *m = strata_lua_check_mesh(L, 1);
    strata_hgrid *g = lua_newuserdatauv(L, sizeof *g, 0);
    memset(g, 0, sizeof *g);
    if (luaL_newmetatable(L, HGRID_MT)) {
        lua_pushcfunction(L, hgrid_gc);
        lua_setfield(L, -2, "__gc");
    }
    lua_setmetatable(L, -2);
    strata_context *ctx = strata_lua_ctx(L);
    strata_status s = strata_hgrid_detect(ctx, m, g);
    if (s == STRATA_ERR_INVALID) {
        lua_pushnil(L);
        lua_pushstring(L, strata_last_error(ctx));
        return 2;
    }
    if (s) return strata_lua_raise(L);
    for (int axis = 0; axis < 2; axis++) {
        size_t n = axis ? g->nz : g->nx;
        const double *v = axis ? g->Z : g->X;
        lua_createtable(L, (int)n, 0);
        for (size_t i = 0; i < n; i++) {
            lua_pushnumber(L, v[i]);
            lua_rawseti(L, -2, (lua_Integer)i + 1);
        }
    }
    return 3;
}

/* _carve_line(grid, axis 0|1, i) -> position of line i (0-based; past the grid too) */
static int l_carve_line(lua_State *L) {
    strata_hgrid *g = luaL_checkudata(L, 1, HGRID_MT);
    lua_pushnumber(L, strata_hgrid_line(g, (int)luaL_checkinteger(L, 2), luaL_checkinteger(L, 3)));
    return 1;
}

/* _carve_patch(grid, mesh, i0, i1, k0, k1) -> mesh (0-based lines, may reach past the grid) */
static int l_carve_patch(lua_State *L) {
    strata_hgrid *g = luaL_checkudata(L, 1, HGRID_MT);
    strata_geo *m = strata_lua_check_mesh(L, 2);
    int64_t r[4];
    for (int i = 0; i < 4; i++) r[i] = luaL_checkinteger(L, 3 + i);
    strata_geo **out = strata_lua_new_geo(L);
    if (strata_hgrid_patch(strata_lua_ctx(L), m, g, r[0], r[1], r[2], r[3], out)) return strata_lua_raise(L);
    strata_lua_geo_ready(L, -1);
    return 1;
}

/* _carve_stitch(ground, region, {rect = {x0, z0, x1, z1}, stitch = {4 booleans}, snap, terrain}) -> mesh, report */
static int l_carve_stitch(lua_State *L) {
    strata_geo *ground = strata_lua_check_mesh(L, 1), *region = strata_lua_check_mesh(L, 2);
    luaL_checktype(L, 3, LUA_TTABLE);
    strata_stitch_opts o;
    memset(&o, 0, sizeof o);
    double rect[4];
    strata_lua_get_vec(L, 3, "rect", rect, 4);
    for (int i = 0; i < 4; i++) o.rect[i] = (float)rect[i];
    lua_getfield(L, 3, "stitch");
    for (int i = 0; i < 4; i++) {
        lua_rawgeti(L, -1, i + 1);
        o.stitch[i] = lua_toboolean(L, -1);
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
    o.snap_m = strata_lua_get_number(L, 3, "snap");
    o.terrain = strata_lua_get_string(L, 3, "terrain");
    strata_stitch_report rep;
    strata_geo **out = strata_lua_new_geo(L);
    if (strata_carve_stitch(strata_lua_ctx(L), ground, region, &o, out, &rep)) return strata_lua_raise(L);
    strata_lua_geo_ready(L, -1);
    lua_createtable(L, 0, 6);
    lua_pushinteger(L, (lua_Integer)rep.removed_faces); lua_setfield(L, -2, "removed_faces");
    lua_pushinteger(L, (lua_Integer)rep.region_faces); lua_setfield(L, -2, "region_faces");
    lua_pushinteger(L, (lua_Integer)rep.seam_points); lua_setfield(L, -2, "seam_points");
    lua_pushinteger(L, (lua_Integer)rep.merged_points); lua_setfield(L, -2, "merged_points");
    lua_pushinteger(L, (lua_Integer)rep.split_faces); lua_setfield(L, -2, "split_faces");
    lua_pushnumber(L, rep.max_seam_dy); lua_setfield(L, -2, "max_seam_dy");
    return 2;
}

void strata_lua_open_carve(lua_State *L) {
    static const luaL_Reg fns[] = {{"_carve_grid", l_carve_grid},
                                   {"_carve_line", l_carve_line},
                                   {"_carve_patch", l_carve_patch},
                                   {"_carve_stitch", l_carve_stitch},
                                   {NULL, NULL}};
    strata_lua_register(L, fns);
}
