/* Surface clean-up after meshing (report 3.4 "Topology"):
 *   mesh:fuse{distance = d}                       -> mesh, {merged, removed_faces, removed_corners, distance}
 *   mesh:keep_sourced(sources [, {tolerance = m}]) -> mesh, {kept, deleted, removed_points, tolerance,
 *                                                           counts = {name = faces}, order = {names}}
 * sources: an ordered list { {"terrain", t}, {"tunnel", {t1, t2}} } (or
 * entries {name = "terrain", t}), or a map {terrain = t, tunnel = {t1}} taken
 * in sorted name order: Lua's table order is never used, so the "source"
 * numbers are the same on every run.
 * Defaults: fuse distance = half the median edge length (the issue asks for
 * half the meshing voxel size; a mesh does not know its voxel, so recipes
 * pass distance = voxel / 2 and the default is the closest thing the mesh
 * itself tells); keep_sourced tolerance = twice the mean edge length.
 * Values, not mutation: each returns a new mesh. */
#include "lua/lstrata.h"
#include "geo/fuse.h"
#include "ray/keep_sourced.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* mesh:fuse{distance = d} */
static int l_fuse(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    lua_settop(L, 2);
    strata_lua_check_keys(L, 2, "fuse", STRATA_KEYS("distance"), 0);
    double d = strata_lua_opt_number(L, 2, "distance", 0);
    if (!isfinite(d) || d < 0) strata_lua_error(L, "fuse: distance must be a finite number >= 0 (got %f)", d);
    int given = 0;
    if (!lua_isnil(L, 2)) {
        lua_getfield(L, 2, "distance");
        given = !lua_isnil(L, -1);
        lua_pop(L, 1);
    }
    if (given && d == 0) strata_lua_error(L, "fuse: distance must be > 0 (leave it out for the default)");
    strata_geo *out = NULL;
    strata_fuse_report r;
    if (strata_mesh_fuse(strata_lua_ctx(L), g, (float)d, &out, &r)) return strata_lua_raise(L);
    strata_lua_push_geo(L, out);
    lua_createtable(L, 0, 4);
    lua_pushinteger(L, (lua_Integer)r.merged_points); lua_setfield(L, -2, "merged");
    lua_pushinteger(L, (lua_Integer)r.removed_faces); lua_setfield(L, -2, "removed_faces");
    lua_pushinteger(L, (lua_Integer)r.removed_corners); lua_setfield(L, -2, "removed_corners");
    lua_pushnumber(L, r.distance_m); lua_setfield(L, -2, "distance");
    return 2;
}

/* Reads one source's meshes (a mesh or a list of meshes at idx) into meshes
 * (NULL: count only). Returns the count. */
static size_t read_meshes(lua_State *L, int idx, const char *name, const strata_geo **meshes) {
    lgeo *u = luaL_testudata(L, idx, STRATA_MESH_MT);
    if (u) {
        if (!u->g) strata_lua_error(L, "keep_sourced: source '%s' is a released mesh", name);
        if (meshes) meshes[0] = u->g;
        return 1;
    }
    if (lua_type(L, idx) != LUA_TTABLE || luaL_testudata(L, idx, STRATA_POINTS_MT) || luaL_testudata(L, idx, STRATA_CURVE_MT))
        strata_lua_error(L, "keep_sourced: source '%s' must be a strata.Mesh or a list of them, got %s%s", name,
                         luaL_typename(L, idx),
                         strcmp(name, "tolerance") == 0 ? " (options go in a second table: keep_sourced(sources, {tolerance = m}))" : "");
    size_t n = (size_t)lua_rawlen(L, idx);
    if (n == 0) strata_lua_error(L, "keep_sourced: source '%s' has an empty mesh list", name);
    for (size_t i = 0; i < n; i++) {
        lua_rawgeti(L, idx, (lua_Integer)i + 1);
        lgeo *m = luaL_testudata(L, -1, STRATA_MESH_MT);
        if (!m || !m->g)
            strata_lua_error(L, "keep_sourced: source '%s': item %d must be a strata.Mesh, got %s", name, (int)i + 1,
                             luaL_typename(L, -1));
        if (meshes) meshes[i] = m->g;
        lua_pop(L, 1); /* the list keeps it alive */
    }
    return n;
}

static int cmp_str(const void *a, const void *b) { return strcmp(*(const char *const *)a, *(const char *const *)b); }

/* mesh:keep_sourced(sources [, {tolerance = m}]) */
static int l_keep_sourced(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    luaL_checktype(L, 2, LUA_TTABLE);
    lua_settop(L, 3);
    strata_lua_check_keys(L, 3, "keep_sourced", STRATA_KEYS("tolerance"), 0);
    double tol = strata_lua_opt_number(L, 3, "tolerance", 0);
    if (!isfinite(tol) || tol < 0) strata_lua_error(L, "keep_sourced: tolerance must be a finite number >= 0 (got %f)", tol);
    if (!lua_isnil(L, 3)) {
        lua_getfield(L, 3, "tolerance");
        if (!lua_isnil(L, -1) && tol == 0) strata_lua_error(L, "keep_sourced: tolerance must be > 0 (leave it out for the default)");
        lua_pop(L, 1);
    }

    /* 4: a list of {name, meshes-value} pairs in processing order */
    lua_newtable(L);
    const int pairs = 4;
    size_t n = (size_t)lua_rawlen(L, 2);
    if (n > 0) {
        /* ordered list form; no other keys allowed (a mixed table is ambiguous) */
        lua_pushnil(L);
        while (lua_next(L, 2)) {
            lua_pop(L, 1);
            if (!lua_isinteger(L, -1) || lua_tointeger(L, -1) < 1 || (size_t)lua_tointeger(L, -1) > n)
                strata_lua_error(L, "keep_sourced: the source list mixes list entries with other keys");
        }
        for (size_t i = 1; i <= n; i++) {
            if (lua_rawgeti(L, 2, (lua_Integer)i) != LUA_TTABLE)
                strata_lua_error(L, "keep_sourced: source %d must be a table {name, mesh_or_list}", (int)i);
            int e = lua_gettop(L);
            int value_index = 2;
            lua_getfield(L, e, "name");
            if (lua_isnil(L, -1)) { lua_pop(L, 1); lua_rawgeti(L, e, 1); }
            else value_index = 1;
            if (lua_type(L, -1) != LUA_TSTRING)
                strata_lua_error(L, "keep_sourced: source %d needs a name string first ({\"terrain\", mesh})", (int)i);
            lua_createtable(L, 2, 0);
            lua_insert(L, -2);
            lua_rawseti(L, -2, 1);                 /* pair[1] = name */
            lua_rawgeti(L, e, value_index);
            lua_rawseti(L, -2, 2);                 /* pair[2] = mesh or list */
            lua_rawseti(L, pairs, (lua_Integer)i);
            lua_settop(L, pairs);
        }
    } else {
        /* name -> meshes map: collect the names, then sort them */
        size_t count = 0;
        lua_pushnil(L);
        while (lua_next(L, 2)) {
            lua_pop(L, 1);
            if (lua_type(L, -1) != LUA_TSTRING)
                strata_lua_error(L, "keep_sourced: source names must be strings (or give an ordered list "
                                 "{{name, mesh}, ...})");
            count++;
        }
        if (count == 0) strata_lua_error(L, "keep_sourced: no sources given");
        const char **names = lua_newuserdatauv(L, count * sizeof *names, 0);
        size_t k = 0;
        lua_pushnil(L);
        while (lua_next(L, 2)) {
            lua_pop(L, 1);
            if (k < count) names[k++] = lua_tostring(L, -1); /* the sources table keeps the key alive */
        }
        qsort(names, k, sizeof *names, cmp_str);
        for (size_t i = 0; i < k; i++) {
            lua_createtable(L, 2, 0);
            lua_pushstring(L, names[i]);
            lua_rawseti(L, -2, 1);
            lua_getfield(L, 2, names[i]);
            lua_rawseti(L, -2, 2);
            lua_rawseti(L, pairs, (lua_Integer)i + 1);
        }
        lua_settop(L, pairs);
        n = k;
    }

    /* C arrays in userdata, so an error below cannot leak them */
    strata_source *src = lua_newuserdatauv(L, n * sizeof *src, 0);
    size_t total = 0;
    for (size_t i = 0; i < n; i++) {
        lua_rawgeti(L, pairs, (lua_Integer)i + 1);
        lua_rawgeti(L, -1, 1);
        const char *name = lua_tostring(L, -1);
        lua_rawgeti(L, -2, 2);
        total += read_meshes(L, lua_gettop(L), name, NULL);
        lua_pop(L, 3);
    }
    const strata_geo **meshes = lua_newuserdatauv(L, (total ? total : 1) * sizeof *meshes, 0);
    size_t *counts = lua_newuserdatauv(L, n * sizeof *counts, 0);
    size_t at = 0;
    for (size_t i = 0; i < n; i++) {
        lua_rawgeti(L, pairs, (lua_Integer)i + 1);
        lua_rawgeti(L, -1, 1);
        src[i].name = lua_tostring(L, -1); /* the pairs table keeps the string alive */
        lua_rawgeti(L, -2, 2);
        src[i].meshes = meshes + at;
        src[i].nmeshes = read_meshes(L, lua_gettop(L), src[i].name, meshes + at);
        at += src[i].nmeshes;
        lua_pop(L, 3);
    }
    strata_geo *out = NULL;
    strata_keep_sourced_report r;
    if (strata_keep_sourced(strata_lua_ctx(L), g, src, n, (float)tol, &out, counts, &r)) return strata_lua_raise(L);
    strata_lua_push_geo(L, out);
    lua_createtable(L, 0, 6);
    lua_pushinteger(L, (lua_Integer)r.kept_faces); lua_setfield(L, -2, "kept");
    lua_pushinteger(L, (lua_Integer)r.deleted_faces); lua_setfield(L, -2, "deleted");
    lua_pushinteger(L, (lua_Integer)r.removed_points); lua_setfield(L, -2, "removed_points");
    lua_pushnumber(L, r.tolerance_m); lua_setfield(L, -2, "tolerance");
    lua_createtable(L, 0, (int)n);
    lua_createtable(L, (int)n, 0);
    for (size_t i = 0; i < n; i++) {
        lua_pushinteger(L, (lua_Integer)counts[i]);
        lua_setfield(L, -3, src[i].name);
        lua_pushstring(L, src[i].name);
        lua_rawseti(L, -2, (lua_Integer)i + 1);
    }
    lua_setfield(L, -3, "order");
    lua_setfield(L, -2, "counts");
    return 2;
}

void strata_lua_open_surface(lua_State *L) {
    lua_getfield(L, LUA_REGISTRYINDEX, "strata.geo_methods");
    lua_pushcfunction(L, l_fuse);
    lua_setfield(L, -2, "fuse");
    lua_pushcfunction(L, l_keep_sourced);
    lua_setfield(L, -2, "keep_sourced");
    lua_pop(L, 1);
}
