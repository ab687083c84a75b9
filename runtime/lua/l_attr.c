/* Attribute maths over the mesh (report chapter 6, the mask chain):
 * mesh:smooth_attr, mesh:curvature, mesh:slope and mesh:height over
 * runtime/geo/attr_ops.h. Declared in lua/strata/ops_attr.lua; options
 * arrive normalised. */
#include "lua/lstrata.h"
#include "geo/attr_ops.h"
#include <stdio.h>
#include <string.h>

/* Pushes a copy of g (a new userdata, not yet ready) and adds the float point
 * attribute `name` with comps components to it; its data in *data. A bad name
 * is an error naming who and the option that gave it. */
static int with_point_attr(lua_State *L, const strata_geo *g, const char *name, int comps, const char *who,
                           const char *option, float **data) {
    if (comps == 1 && (!strcmp(name, "P") || !strcmp(name, "N") || !strcmp(name, "uv") || !strcmp(name, "Cd")))
        strata_lua_error(L, "%s: option '%s': '%s' is a reserved attribute (positions, normals, uv, colours); pick another name",
                         who, option, name);
    strata_geo **out = strata_lua_new_geo(L);
    int slot = lua_gettop(L);
    *out = strata_geo_clone(g);
    if (!*out) strata_lua_error(L, "out of memory copying the mesh");
    *data = strata_geo_add(strata_lua_ctx(L), *out, STRATA_POINT, name, STRATA_FLOAT, comps);
    if (!*data) {
        strata_context *ctx = strata_lua_ctx(L);
        if (strata_last_status(ctx) == STRATA_ERR_INVALID)
            strata_lua_error(L, "%s: option '%s': %s", who, option, strata_last_error(ctx));
        strata_lua_raise(L);
    }
    return slot;
}

/* "P, N, ao" (the float point attributes), for messages */
static void push_point_names(lua_State *L, const strata_geo *g) {
    luaL_Buffer b;
    luaL_buffinit(L, &b);
    int any = 0;
    for (size_t i = 0; i < g->nattrs; i++) {
        const strata_attr *a = &g->attrs[i];
        if (a->cls != STRATA_POINT || a->type != STRATA_FLOAT) continue;
        if (any) luaL_addstring(&b, ", ");
        luaL_addstring(&b, a->name);
        any = 1;
    }
    luaL_pushresult(&b);
}

/* The values to smooth: a float point attribute's name, or an Array with
 * one element per point. Errors name the op and the argument. */
static const float *source_values(lua_State *L, int idx, const strata_geo *g, int *comps) {
    const char *who = "mesh:smooth_attr";
    if (lua_type(L, idx) == LUA_TSTRING) {
        const char *name = lua_tostring(L, idx);
        const strata_attr *a = strata_geo_find(g, STRATA_POINT, name);
        if (!a) {
            const strata_attr *other = strata_geo_find_any(g, name);
            if (other)
                strata_lua_error(L, "%s: attribute '%s' is a %s attribute; it smooths point attributes", who, name,
                                 strata_attr_class_name(other->cls));
            push_point_names(L, g);
            strata_lua_error(L, "%s: the mesh has no point attribute '%s' (its float point attributes: %s)", who, name,
                             lua_tostring(L, -1));
        }
        if (a->type != STRATA_FLOAT)
            strata_lua_error(L, "%s: attribute '%s' holds integers; it smooths float attributes (ids and groups have no in-between values)",
                             who, name);
        *comps = a->components;
        return a->data->data;
    }
    larray *a = strata_lua_check_array(L, idx);
    if (a->type != STRATA_FLOAT)
        strata_lua_error(L, "%s: the Array holds integers; it smooths float values (a * 1.0 is a float Array)", who);
    if (a->n != g->npoints)
        strata_lua_error(L, "%s: the Array has %d values but the mesh has %d points (it smooths one value per point)", who,
                         (int)a->n, (int)g->npoints);
    *comps = a->comps;
    return a->buf->data;
}

/* Mesh.smooth_attr(mesh, attr, {iterations, strength, out}) -> mesh | Array */
static int l_smooth_attr(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    strata_smooth_opts o;
    o.iterations = (int)strata_lua_get_integer(L, 3, "iterations");
    o.strength = (float)strata_lua_get_number(L, 3, "strength");
    const char *out_name = strata_lua_get_string(L, 3, "out");
    int comps = 1;
    const float *in = source_values(L, 2, g, &comps);
    const int named = lua_type(L, 2) == LUA_TSTRING;
    if (!out_name && named) out_name = lua_tostring(L, 2);
    if (out_name) { /* a copy of the mesh with the attribute `out_name` */
        float *data = NULL;
        int slot = with_point_attr(L, g, out_name, comps, "mesh:smooth_attr", "out", &data);
        if (strata_smooth_point_values(strata_lua_ctx(L), g, in, comps, &o, data)) return strata_lua_raise(L);
        strata_lua_geo_ready(L, slot);
        return 1;
    }
    /* an Array in, no `out`: a new Array */
    size_t bytes;
    if (strata_mul_overflow(g->npoints, (size_t)comps * sizeof(float), &bytes))
        return strata_lua_error(L, "mesh:smooth_attr: too many values");
    larray *r = strata_lua_new_array(L); /* userdata first: a Lua failure leaks no buffer */
    r->buf = strata_buffer_new(bytes ? bytes : 4);
    if (!r->buf) return strata_lua_error(L, "mesh:smooth_attr: out of memory for %d values", (int)(g->npoints * (size_t)comps));
    r->n = g->npoints;
    r->comps = comps;
    r->type = STRATA_FLOAT;
    if (strata_smooth_point_values(strata_lua_ctx(L), g, in, comps, &o, r->buf->data)) return strata_lua_raise(L);
    return 1;
}

/* Mesh.curvature(mesh, {name, smooth}) -> mesh, {min, max, mean, boundary_points} */
static int l_curvature(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    const char *name = strata_lua_get_string(L, 2, "name");
    int smooth = (int)strata_lua_get_integer(L, 2, "smooth");
    float *H = NULL;
    int slot = with_point_attr(L, g, name, 1, "mesh:curvature", "name", &H);
    strata_curvature_report rep;
    if (strata_mean_curvature(strata_lua_ctx(L), g, smooth, H, &rep)) return strata_lua_raise(L);
    strata_lua_geo_ready(L, slot);
    lua_createtable(L, 0, 4);
    lua_pushnumber(L, rep.min); lua_setfield(L, -2, "min");
    lua_pushnumber(L, rep.max); lua_setfield(L, -2, "max");
    lua_pushnumber(L, rep.mean); lua_setfield(L, -2, "mean");
    lua_pushinteger(L, (lua_Integer)rep.boundary_points); lua_setfield(L, -2, "boundary_points");
    return 2;
}

/* Mesh.slope(mesh, {name}) -> mesh */
static int l_slope(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    const char *name = strata_lua_get_string(L, 2, "name");
    float *d = NULL;
    int slot = with_point_attr(L, g, name, 1, "mesh:slope", "name", &d);
    if (strata_slope_deg(strata_lua_ctx(L), g, d)) return strata_lua_raise(L);
    strata_lua_geo_ready(L, slot);
    return 1;
}

/* Mesh.height(mesh, {name, min, max}) -> mesh; min / max default to the Y bounds */
static int l_height(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    const char *name = strata_lua_get_string(L, 2, "name");
    float lo[3], hi[3];
    strata_geo_bounds(g, lo, hi);
    int has_min = strata_lua_has(L, 2, "min"), has_max = strata_lua_has(L, 2, "max");
    double mn = has_min ? strata_lua_get_number(L, 2, "min") : (g->npoints ? lo[1] : 0);
    double mx = has_max ? strata_lua_get_number(L, 2, "max") : (g->npoints ? hi[1] : 0);
    if ((has_min || has_max) && !(mx > mn)) {
        char a[32], b[32]; /* lua_pushfstring has no %g */
        snprintf(a, sizeof a, "%g", mx);
        snprintf(b, sizeof b, "%g", mn);
        return strata_lua_error(L, "mesh:height: max (%s%s) must be more than min (%s%s)", a,
                                has_max ? "" : ", the mesh's top", b, has_min ? "" : ", the mesh's bottom");
    }
    float *d = NULL;
    int slot = with_point_attr(L, g, name, 1, "mesh:height", "name", &d);
    if (strata_height01(strata_lua_ctx(L), g, mn, mx, d)) return strata_lua_raise(L);
    strata_lua_geo_ready(L, slot);
    return 1;
}

void strata_lua_open_attr(lua_State *L) {
    static const luaL_Reg fns[] = {{"Mesh.smooth_attr", l_smooth_attr}, {"Mesh.curvature", l_curvature},
                                   {"Mesh.slope", l_slope}, {"Mesh.height", l_height}, {NULL, NULL}};
    strata_lua_register(L, fns);
}
