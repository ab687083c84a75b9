/* The game mesh (report chapter 5): mesh:reduce and the UV operations.
 * Declared, documented and checked in lua/strata/ops_game.lua; options
 * arrive normalised by the registry. */
#include "lua/lstrata.h"
#include "geo/reduce.h"
#include "ray/hausdorff.h"
#include "ray/uv.h"
#include <stdio.h>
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
    o.regularize = strata_lua_get_number(L, 2, "regularize");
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
    lua_pushboolean(L, r.target_met); lua_setfield(L, -2, "target_met");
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

/* _project_uvs(mesh, names, counts, meshes, modes, scales) -> mesh,
 * {unassigned, wrapped, seam_points}, {faces per source} (validated in
 * lua/strata/ops_game.lua) */
static int l_project_uvs(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    luaL_checktype(L, 2, LUA_TTABLE);
    luaL_checktype(L, 3, LUA_TTABLE);
    luaL_checktype(L, 4, LUA_TTABLE);
    luaL_checktype(L, 5, LUA_TTABLE);
    luaL_checktype(L, 6, LUA_TTABLE);
    size_t n = lua_rawlen(L, 2), nm = lua_rawlen(L, 4);
    if (n == 0 || n > STRATA_UV_MAX_SOURCES)
        return strata_lua_error(L, "mesh:project_uvs: give 1 to %d sources", STRATA_UV_MAX_SOURCES);
    strata_uv_source src[STRATA_UV_MAX_SOURCES];
    const strata_geo **meshes = lua_newuserdatauv(L, (nm ? nm : 1) * sizeof *meshes, 0);
    for (size_t i = 0; i < nm; i++) {
        lua_rawgeti(L, 4, (lua_Integer)i + 1);
        meshes[i] = strata_lua_check_mesh(L, -1);
        lua_pop(L, 1); /* the list keeps it alive */
    }
    size_t at = 0;
    for (size_t i = 0; i < n; i++) {
        lua_rawgeti(L, 2, (lua_Integer)i + 1);
        src[i].name = lua_tostring(L, -1);
        lua_pop(L, 1); /* the names table keeps the string */
        if (!src[i].name || !*src[i].name || strlen(src[i].name) > 53)
            return strata_lua_error(L, "mesh:project_uvs: source %d needs a name of 1 to 53 characters", (int)i + 1);
        lua_rawgeti(L, 3, (lua_Integer)i + 1);
        size_t c = (size_t)lua_tointeger(L, -1);
        lua_pop(L, 1);
        lua_rawgeti(L, 5, (lua_Integer)i + 1);
        src[i].mode = (strata_uv_mode)lua_tointeger(L, -1);
        lua_pop(L, 1);
        lua_rawgeti(L, 6, (lua_Integer)i + 1);
        src[i].scale = (float)lua_tonumber(L, -1);
        lua_pop(L, 1);
        if (at + c > nm) return strata_lua_error(L, "internal: mesh:project_uvs: mesh counts");
        src[i].meshes = meshes + at;
        src[i].nmeshes = c;
        at += c;
    }
    strata_uv_report r;
    strata_geo **out = strata_lua_new_geo(L);
    int slot = lua_gettop(L);
    if (strata_project_uvs(strata_lua_ctx(L), g, src, n, out, &r)) return strata_lua_raise(L);
    strata_lua_geo_ready(L, slot);
    lua_createtable(L, 0, 3);
    lua_pushinteger(L, (lua_Integer)r.unassigned); lua_setfield(L, -2, "unassigned");
    lua_pushinteger(L, (lua_Integer)r.wrapped); lua_setfield(L, -2, "wrapped");
    lua_pushinteger(L, (lua_Integer)r.seam_points); lua_setfield(L, -2, "seam_points");
    lua_createtable(L, (int)n, 0);
    for (size_t i = 0; i < n; i++) {
        lua_pushinteger(L, (lua_Integer)r.faces[i]);
        lua_rawseti(L, -2, (lua_Integer)i + 1);
    }
    return 3;
}

/* Mesh.smooth_uvs(mesh, {iterations, strength, conformal, conformal_iterations})
 * -> mesh, {charts, cg_iterations, residual} */
/* A point uv (a grid's, a loaded file's) as every corner's: a copy with a
 * vertex uv in its place, held in a userdata pushed on the stack; or g
 * itself when it has a vertex uv already (or no float x2 point uv). */
static strata_geo *corner_uv_copy(lua_State *L, strata_geo *g) {
    const strata_attr *pv = strata_geo_find(g, STRATA_POINT, "uv");
    if (strata_geo_find(g, STRATA_VERTEX, "uv") || !pv || pv->type != STRATA_FLOAT || pv->components != 2) return g;
    strata_context *ctx = strata_lua_ctx(L);
    strata_geo **slot = strata_lua_new_geo(L);
    *slot = strata_geo_clone(g);
    if (!*slot) { strata_lua_error(L, "mesh:smooth_uvs: out of memory"); return NULL; }
    pv = strata_geo_find(*slot, STRATA_POINT, "uv");
    const float *src = pv->data->data;
    float *d = strata_geo_add(ctx, *slot, STRATA_VERTEX, "uv", STRATA_FLOAT, 2);
    if (!d) { strata_lua_raise(L); return NULL; }
    pv = strata_geo_find(*slot, STRATA_POINT, "uv"); /* adding may move the attribute table */
    src = pv->data->data;
    const uint32_t *cp = strata_geo_corners(*slot);
    for (size_t c = 0; c < (*slot)->ncorners; c++) {
        d[2 * c] = src[2 * (size_t)cp[c]];
        d[2 * c + 1] = src[2 * (size_t)cp[c] + 1];
    }
    strata_geo_remove(*slot, STRATA_POINT, "uv");
    return *slot;
}

static int l_smooth_uvs(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    strata_context *ctx = strata_lua_ctx(L);
    g = corner_uv_copy(L, g);
    int it = (int)strata_lua_get_integer(L, 2, "iterations");
    float strength = (float)strata_lua_get_number(L, 2, "strength");
    int conformal = strata_lua_get_bool(L, 2, "conformal");
    int cg = (int)strata_lua_get_integer(L, 2, "conformal_iterations");
    strata_uv_relax_report rr;
    memset(&rr, 0, sizeof rr);
    strata_geo **tmp = NULL;
    const strata_geo *src = g;
    if (conformal) {
        tmp = strata_lua_new_geo(L); /* the relaxed mesh, released by __gc */
        if (strata_relax_uvs(ctx, g, cg, 1e-7, tmp, &rr)) return strata_lua_raise(L);
        src = *tmp;
    }
    strata_geo **out = strata_lua_new_geo(L);
    int slot = lua_gettop(L);
    if (strata_smooth_uvs(ctx, src, it, strength, out)) return strata_lua_raise(L);
    strata_lua_geo_ready(L, slot);
    lua_createtable(L, 0, 3);
    lua_pushinteger(L, (lua_Integer)rr.charts); lua_setfield(L, -2, "charts");
    lua_pushinteger(L, rr.iterations); lua_setfield(L, -2, "cg_iterations");
    lua_pushnumber(L, rr.residual); lua_setfield(L, -2, "residual");
    return 2;
}

/* Mesh.transfer_uvs(lo, hi) -> mesh, {faces, far, max_distance} */
static int l_transfer_uvs(lua_State *L) {
    strata_geo *lo = strata_lua_check_mesh(L, 1), *hi = strata_lua_check_mesh(L, 2);
    strata_uv_transfer_report r;
    strata_geo **out = strata_lua_new_geo(L);
    int slot = lua_gettop(L);
    if (strata_transfer_uvs(strata_lua_ctx(L), lo, hi, out, &r)) return strata_lua_raise(L);
    strata_lua_geo_ready(L, slot);
    if (r.far_points)
        strata_warn(strata_lua_ctx(L), "mesh:transfer_uvs: %zu corners lie farther than 1 m from the dense faces they read "
                    "(up to %.3g m): is the dense mesh the one this mesh came from?", r.far_points, r.max_distance);
    lua_createtable(L, 0, 3);
    lua_pushinteger(L, (lua_Integer)r.faces); lua_setfield(L, -2, "faces");
    lua_pushinteger(L, (lua_Integer)r.far_points); lua_setfield(L, -2, "far");
    lua_pushnumber(L, r.max_distance); lua_setfield(L, -2, "max_distance");
    return 2;
}

static void push_quality(lua_State *L, const strata_uv_quality *q) {
    lua_createtable(L, 0, 5);
    lua_pushnumber(L, q->stretch_median); lua_setfield(L, -2, "stretch_median");
    lua_pushnumber(L, q->stretch_p95); lua_setfield(L, -2, "stretch_p95");
    lua_pushnumber(L, q->stretch_max); lua_setfield(L, -2, "stretch_max");
    lua_pushinteger(L, (lua_Integer)q->flipped); lua_setfield(L, -2, "flipped");
    lua_pushinteger(L, (lua_Integer)q->faces); lua_setfield(L, -2, "faces");
}

/* Mesh.uv_quality(mesh) -> mesh with detail attributes, report */
static int l_uv_quality(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    strata_context *ctx = strata_lua_ctx(L);
    const char *names[STRATA_UV_MAX_SOURCES];
    size_t n = 0;
    for (size_t i = 0; i < g->nattrs && n < STRATA_UV_MAX_SOURCES; i++)
        if (g->attrs[i].cls == STRATA_DETAIL && strncmp(g->attrs[i].name, "uv_source:", 10) == 0)
            names[n++] = g->attrs[i].name + 10;
    strata_uv_quality worst, q;
    memset(&worst, 0, sizeof worst);
    memset(&q, 0, sizeof q);
    strata_geo **out = strata_lua_new_geo(L);
    int slot = lua_gettop(L);
    *out = strata_geo_clone(g);
    if (!*out) return strata_lua_error(L, "mesh:uv_quality: out of memory");
    int32_t *bad = strata_geo_add(ctx, *out, STRATA_FACE, "uv_folded", STRATA_INT, 1);
    if (!bad) return strata_lua_raise(L);
    lua_createtable(L, 0, (int)n); /* sources */
    int sources = lua_gettop(L);
    for (size_t i = 0; i < (n ? n : 1); i++) {
        char attr[STRATA_ATTR_NAME_MAX];
        const char *name = n ? names[i] : NULL;
        const char *group = name;
        if (name) {
            snprintf(attr, sizeof attr, "group:%s", name);
            /* one source without its group owns every face (as in project_uvs) */
            if (!strata_geo_find(g, STRATA_FACE, attr)) {
                if (n > 1) continue;
                group = NULL;
            }
        }
        if (strata_uv_quality_of(ctx, g, group, &q, bad)) return strata_lua_raise(L);
        if (name) {
            push_quality(L, &q);
            lua_setfield(L, sources, name);
        }
        if (q.stretch_median > worst.stretch_median) worst.stretch_median = q.stretch_median;
        if (q.stretch_p95 > worst.stretch_p95) worst.stretch_p95 = q.stretch_p95;
        if (q.stretch_max > worst.stretch_max) worst.stretch_max = q.stretch_max;
        worst.flipped += q.flipped;
        worst.faces += q.faces;
    }
    if (n == 0) worst = q;
    float *d;
    if (!(d = strata_geo_add(ctx, *out, STRATA_DETAIL, "uv_stretch_median", STRATA_FLOAT, 1))) return strata_lua_raise(L);
    d[0] = (float)worst.stretch_median;
    if (!(d = strata_geo_add(ctx, *out, STRATA_DETAIL, "uv_stretch_p95", STRATA_FLOAT, 1))) return strata_lua_raise(L);
    d[0] = (float)worst.stretch_p95;
    if (!(d = strata_geo_add(ctx, *out, STRATA_DETAIL, "uv_stretch_max", STRATA_FLOAT, 1))) return strata_lua_raise(L);
    d[0] = (float)worst.stretch_max;
    int32_t *fl = strata_geo_add(ctx, *out, STRATA_DETAIL, "uv_flipped", STRATA_INT, 1);
    if (!fl) return strata_lua_raise(L);
    fl[0] = (int32_t)worst.flipped;
    strata_lua_geo_ready(L, slot);
    lua_pushvalue(L, slot);
    push_quality(L, &worst);
    lua_pushvalue(L, sources);
    lua_setfield(L, -2, "sources");
    return 2;
}

void strata_lua_open_game(lua_State *L) {
    static const luaL_Reg fns[] = {{"_reduce", l_reduce}, {"_hausdorff", l_hausdorff}, {"_project_uvs", l_project_uvs},
                                    {"Mesh.smooth_uvs", l_smooth_uvs}, {"Mesh.transfer_uvs", l_transfer_uvs},
                                    {"Mesh.uv_quality", l_uv_quality}, {NULL, NULL}};
    strata_lua_register(L, fns);
}
