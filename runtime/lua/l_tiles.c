/* Tiles (issue 13; runtime/geo/tiles.c): mesh:tiles, points:tiles and the
 * file helpers of S.export.tiles. Declared in lua/strata/ops_tiles.lua, which
 * shapes the results into tile tables and builds the manifest. */
#include "lua/lstrata.h"
#include "geo/tiles.h"
#include "io/io.h"
#include <math.h>
#include <string.h>

static void read_opts(lua_State *L, int idx, strata_tiles_opts *o, int with_snap) {
    memset(o, 0, sizeof *o);
    o->size_m = strata_lua_get_number(L, idx, "size");
    strata_lua_get_vec(L, idx, "origin", o->origin, 2);
    o->snap_m = with_snap ? strata_lua_get_number(L, idx, "snap") : 0;
}

/* Pushes {geo...} and {ix, iz, minx, minz, maxx, maxz, ...}, moving each
 * tile's geometry into its userdata; the holder (on the stack below) frees
 * whatever is left if Lua runs out of memory meanwhile. */
static void push_tiles(lua_State *L, strata_tile *tiles, size_t n) {
    lua_createtable(L, (int)n, 0);
    lua_createtable(L, (int)(6 * n), 0);
    for (size_t i = 0; i < n; i++) {
        strata_geo **slot = strata_lua_new_geo(L);
        *slot = tiles[i].geo;
        tiles[i].geo = NULL;
        strata_lua_geo_ready(L, lua_gettop(L));
        lua_rawseti(L, -3, (lua_Integer)i + 1);
        lua_Integer at = (lua_Integer)(6 * i);
        lua_pushinteger(L, (lua_Integer)tiles[i].ix); lua_rawseti(L, -2, at + 1);
        lua_pushinteger(L, (lua_Integer)tiles[i].iz); lua_rawseti(L, -2, at + 2);
        double r[4] = {tiles[i].min[0], tiles[i].min[1], tiles[i].max[0], tiles[i].max[1]};
        for (int k = 0; k < 4; k++) { lua_pushnumber(L, r[k]); lua_rawseti(L, -2, at + 3 + k); }
    }
}

typedef struct tiles_holder { strata_tile *t; size_t n; } tiles_holder;
static int holder_gc(lua_State *L) {
    tiles_holder *h = lua_touserdata(L, 1);
    strata_tiles_free(h->t, h->n);
    h->t = NULL;
    h->n = 0;
    return 0;
}
static tiles_holder *new_holder(lua_State *L) {
    tiles_holder *h = lua_newuserdatauv(L, sizeof *h, 0);
    h->t = NULL;
    h->n = 0;
    lua_createtable(L, 0, 1);
    lua_pushcfunction(L, holder_gc);
    lua_setfield(L, -2, "__gc");
    lua_setmetatable(L, -2);
    return h;
}

/* _tiles(mesh, {size, origin, snap}) -> {meshes}, {cells}, {split, new_points, snapped, snap} */
static int l_tiles(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    luaL_checktype(L, 2, LUA_TTABLE);
    strata_tiles_opts o;
    read_opts(L, 2, &o, 1);
    tiles_holder *h = new_holder(L);
    strata_tiles_report rep;
    if (strata_mesh_tiles(strata_lua_ctx(L), g, &o, &h->t, &h->n, &rep)) return strata_lua_raise(L);
    push_tiles(L, h->t, h->n);
    lua_createtable(L, 0, 4);
    lua_pushinteger(L, (lua_Integer)rep.split_faces); lua_setfield(L, -2, "split");
    lua_pushinteger(L, (lua_Integer)rep.new_points); lua_setfield(L, -2, "new_points");
    lua_pushinteger(L, (lua_Integer)rep.snapped_points); lua_setfield(L, -2, "snapped");
    lua_pushnumber(L, rep.snap_m); lua_setfield(L, -2, "snap");
    return 3;
}

/* _points_tiles(points, {size, origin}) -> {points}, {cells} */
static int l_points_tiles(lua_State *L) {
    strata_geo *g = strata_lua_check_geo(L, 1);
    luaL_checktype(L, 2, LUA_TTABLE);
    strata_tiles_opts o;
    read_opts(L, 2, &o, 0);
    tiles_holder *h = new_holder(L);
    if (strata_points_tiles(strata_lua_ctx(L), g, &o, &h->t, &h->n)) return strata_lua_raise(L);
    push_tiles(L, h->t, h->n);
    return 2;
}

static int ends_with(const char *s, const char *suffix) {
    size_t a = strlen(s), b = strlen(suffix);
    return a >= b && strcmp(s + a - b, suffix) == 0;
}

/* _tiles_save(geometry, path, warn): writes one tile's file. Every tile has the
 * same attributes, so only the first save (warn true) goes through
 * strata_save's warning about what the format drops; the others would repeat
 * it once per tile. Tiles are not remembered for the preview (the level is). */
static int l_tiles_save(lua_State *L) {
    strata_geo *g = strata_lua_check_geo(L, 1);
    const char *path = luaL_checkstring(L, 2);
    int warn = lua_toboolean(L, 3);
    strata_lua_check_write(L, "S.export.tiles", path);
    strata_context *ctx = strata_lua_ctx(L);
    strata_status s;
    if (warn) s = strata_save(ctx, g, path, NULL);
    else if (strata_geo_has_nonfinite(g, 1)) return strata_lua_error(L, "S.export.tiles: %s: the geometry holds NaN or Inf", path);
    else if (ends_with(path, ".obj")) s = strata_obj_write(ctx, g, path);
    else if (ends_with(path, ".glb")) s = strata_glb_write(ctx, g, path);
    else s = strata_ply_write(ctx, g, path, 0);
    if (s) return strata_lua_raise(L);
    return 0;
}

/* _tiles_number(x, "float" | "double") -> text: '.' whatever the locale (a
 * recipe may call os.setlocale), shortest digits that read back to the same
 * float (at most %.9g) or double (at most %.17g). */
static int l_tiles_number(lua_State *L) {
    double v = luaL_checknumber(L, 1);
    const char *kind = luaL_optstring(L, 2, "float");
    char buf[40];
    if (!isfinite(v)) return strata_lua_error(L, "S.export.tiles: a number in the manifest is not finite");
    int n = strcmp(kind, "double") == 0 ? strata_format_double(buf, v) : strata_format_float(buf, (float)v);
    lua_pushlstring(L, buf, (size_t)n);
    return 1;
}

/* _tiles_write_text(path, text): the manifest, written atomically */
static int l_tiles_write_text(lua_State *L) {
    const char *path = luaL_checkstring(L, 1);
    size_t len;
    const char *text = luaL_checklstring(L, 2, &len);
    strata_lua_check_write(L, "S.export.tiles", path);
    if (strata_write_file_atomic(strata_lua_ctx(L), path, text, len)) return strata_lua_raise(L);
    return 0;
}

/* _tiles_check_write(path): the sandbox's check, worded for S.export.tiles,
 * before the folder is made */
static int l_tiles_check_write(lua_State *L) {
    strata_lua_check_write(L, "S.export.tiles", luaL_checkstring(L, 1));
    return 0;
}

void strata_lua_open_tiles(lua_State *L) {
    static const luaL_Reg fns[] = {{"_tiles", l_tiles},
                                   {"_points_tiles", l_points_tiles},
                                   {"_tiles_save", l_tiles_save},
                                   {"_tiles_number", l_tiles_number},
                                   {"_tiles_write_text", l_tiles_write_text},
                                   {"_tiles_check_write", l_tiles_check_write},
                                   {NULL, NULL}};
    strata_lua_register(L, fns);
}
