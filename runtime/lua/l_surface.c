/* Surface clean-up after meshing (report 3.4 "Topology"): mesh:fuse and
 * mesh:keep_sourced. Declared, documented and checked in
 * lua/strata/ops_surface.lua, which also turns keep_sourced's two source
 * table shapes into flat lists for _keep_sourced below.
 * Defaults: fuse distance = half the median edge length (the issue asks for
 * half the meshing voxel size; a mesh does not know its voxel, so recipes
 * pass distance = voxel / 2 and the default is the closest thing the mesh
 * itself tells); keep_sourced tolerance = twice the mean edge length. The core
 * takes 0 for "the default", so an absent option is passed as 0 and a given
 * one must stay > 0 as a float. Values, not mutation: each returns a new mesh. */
#include "lua/lstrata.h"
#include "geo/fuse.h"
#include "ray/keep_sourced.h"
#include <string.h>

/* Raises the context's last error under the op's display name, in place of
 * the core's own prefix ("fuse: " -> "mesh:fuse: "). */
static int raise_as(lua_State *L, const char *display, const char *core_prefix) {
    strata_context *ctx = strata_lua_ctx(L);
    const char *m = strata_last_error(ctx);
    if (!m || !*m) m = strata_status_name(strata_last_status(ctx));
    size_t n = strlen(core_prefix);
    if (strncmp(m, core_prefix, n) == 0) m += n;
    return strata_lua_error(L, "%s: %s", display, m);
}

/* A positive option as the float the core takes (0 when absent: the default).
 * A value that is positive as a double but 0 as a float would silently mean
 * the default, so it is refused. */
static float positive_float(lua_State *L, int idx, const char *name, const char *display) {
    if (!strata_lua_has(L, idx, name)) return 0;
    double d = strata_lua_get_number(L, idx, name);
    float f = (float)d;
    if (!(f > 0)) strata_lua_error(L, "%s: option '%s' (%f m) is too small for a float; leave it out for the default", display, name, (lua_Number)d);
    return f;
}

/* mesh:fuse(o) -> mesh, {merged, removed_faces, removed_corners, distance} */
static int l_fuse(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    float d = positive_float(L, 2, "distance", "mesh:fuse");
    strata_fuse_report r;
    strata_geo **out = strata_lua_new_geo(L);
    if (strata_mesh_fuse(strata_lua_ctx(L), g, d, out, &r)) return raise_as(L, "mesh:fuse", "fuse: ");
    lua_createtable(L, 0, 4);
    lua_pushinteger(L, (lua_Integer)r.merged_points); lua_setfield(L, -2, "merged");
    lua_pushinteger(L, (lua_Integer)r.removed_faces); lua_setfield(L, -2, "removed_faces");
    lua_pushinteger(L, (lua_Integer)r.removed_corners); lua_setfield(L, -2, "removed_corners");
    lua_pushnumber(L, r.distance_m); lua_setfield(L, -2, "distance");
    return 2;
}

/* _keep_sourced(mesh, names, counts, meshes, tolerance | nil) -> mesh, {kept, deleted,
 * removed_points, tolerance}, {faces per source}
 * names: the sources in processing order; counts[i]: how many of the flat
 * list meshes belong to source i (in order). */
static int l_keep_sourced(lua_State *L) {
    lua_settop(L, 5);
    strata_geo *g = strata_lua_check_mesh(L, 1);
    float tol = 0;
    if (!lua_isnil(L, 5)) {
        double d = lua_tonumber(L, 5);
        tol = (float)d;
        if (!(tol > 0)) strata_lua_error(L, "mesh:keep_sourced: option 'tolerance' (%f m) is too small for a float; leave it out for the default", (lua_Number)d);
    }
    size_t n = (size_t)lua_rawlen(L, 2), total = (size_t)lua_rawlen(L, 4);
    if (n == 0 || (size_t)lua_rawlen(L, 3) != n) strata_lua_error(L, "internal: mesh:keep_sourced: source lists");
    /* C arrays in userdata (left on the stack), so an error cannot leak them */
    strata_source *src = lua_newuserdatauv(L, n * sizeof *src, 0);
    const strata_geo **meshes = lua_newuserdatauv(L, (total ? total : 1) * sizeof *meshes, 0);
    size_t *counts = lua_newuserdatauv(L, n * sizeof *counts, 0);
    size_t at = 0;
    for (size_t i = 0; i < n; i++) {
        lua_rawgeti(L, 2, (lua_Integer)i + 1);
        src[i].name = lua_tostring(L, -1); /* the names list keeps the string alive */
        lua_pop(L, 1);
        lua_rawgeti(L, 3, (lua_Integer)i + 1);
        size_t c = (size_t)lua_tointeger(L, -1);
        lua_pop(L, 1);
        if (!src[i].name || c > total - at) strata_lua_error(L, "internal: mesh:keep_sourced: source lists");
        src[i].meshes = meshes + at;
        src[i].nmeshes = c;
        for (size_t k = 0; k < c; k++, at++) {
            lua_rawgeti(L, 4, (lua_Integer)at + 1);
            lgeo *u = luaL_testudata(L, -1, STRATA_MESH_MT);
            if (!u) strata_lua_error(L, "internal: mesh:keep_sourced: not a mesh");
            if (!u->g) strata_lua_error(L, "mesh:keep_sourced: source '%s' has a released mesh", src[i].name);
            meshes[at] = u->g;
            lua_pop(L, 1); /* the list keeps it alive */
        }
    }
    strata_keep_sourced_report r;
    strata_geo **out = strata_lua_new_geo(L);
    if (strata_keep_sourced(strata_lua_ctx(L), g, src, n, tol, out, counts, &r))
        return raise_as(L, "mesh:keep_sourced", "keep_sourced: ");
    lua_createtable(L, 0, 4);
    lua_pushinteger(L, (lua_Integer)r.kept_faces); lua_setfield(L, -2, "kept");
    lua_pushinteger(L, (lua_Integer)r.deleted_faces); lua_setfield(L, -2, "deleted");
    lua_pushinteger(L, (lua_Integer)r.removed_points); lua_setfield(L, -2, "removed_points");
    lua_pushnumber(L, r.tolerance_m); lua_setfield(L, -2, "tolerance");
    lua_createtable(L, (int)n, 0);
    for (size_t i = 0; i < n; i++) {
        lua_pushinteger(L, (lua_Integer)counts[i]);
        lua_rawseti(L, -2, (lua_Integer)i + 1);
    }
    return 3;
}

void strata_lua_open_surface(lua_State *L) {
    static const luaL_Reg fns[] = {{"Mesh.fuse", l_fuse}, {"_keep_sourced", l_keep_sourced}, {NULL, NULL}};
    strata_lua_register(L, fns);
}
