/* Lua bindings for editing geometry: transform, curve slices, face selection
 * and group masks (declared in lua/strata/ops_edit.lua; the core is
 * runtime/geo/edit.c). Each receives the registry's normalised options. */
#include "lua/lstrata.h"
#include "geo/edit.h"
#include <string.h>

/* Raises the context's last error under the op's display name: the core's
 * "select: ..." becomes "mesh:select: ..." (the registry's wording). */
static int raise_as(lua_State *L, const char *display, const char *core_name) {
    strata_context *ctx = strata_lua_ctx(L);
    const char *m = strata_last_error(ctx);
    if (!m || !*m) m = strata_status_name(strata_last_status(ctx));
    size_t n = strlen(core_name);
    if (strncmp(m, core_name, n) == 0 && m[n] == ':' && m[n + 1] == ' ') m += n + 2;
    return strata_lua_error(L, "%s: %s", display, m);
}

/* g:transform(o) -> a transformed copy */
static int l_transform(lua_State *L) {
    strata_geo *g = strata_lua_check_geo(L, 1);
    strata_transform_opts o;
    memset(&o, 0, sizeof o);
    strata_lua_get_vec(L, 2, "translate", o.translate, 3);
    strata_lua_get_vec(L, 2, "rotate", o.rotate, 3);
    strata_lua_get_vec(L, 2, "scale", o.scale, 3);
    strata_lua_get_vec(L, 2, "pivot", o.pivot, 3);
    o.order = strata_lua_get_string(L, 2, "order");
    strata_geo **out = strata_lua_new_geo(L);
    *out = strata_geo_clone(g);
    if (!*out) return strata_lua_error(L, "geometry:transform: out of memory");
    strata_lua_geo_ready(L, -1);
    if (strata_geo_transform(strata_lua_ctx(L), *out, &o)) return raise_as(L, "geometry:transform", "transform");
    return 1;
}

/* c:slice(o) -> an open curve */
static int l_slice(lua_State *L) {
    strata_geo *c = strata_lua_check_geo(L, 1);
    double from = strata_lua_get_number(L, 2, "from"), to = strata_lua_get_number(L, 2, "to");
    const char *by = strata_lua_get_string(L, 2, "by");
    strata_slice_by b = by && strcmp(by, "length") == 0 ? STRATA_SLICE_LENGTH : STRATA_SLICE_INDEX;
    strata_geo **out = strata_lua_new_geo(L);
    if (strata_curve_slice(strata_lua_ctx(L), c, b, from, to, out)) return raise_as(L, "curve:slice", "slice");
    strata_lua_geo_ready(L, -1);
    return 1;
}

/* select and delete: group (a list of names, made by the registry type), where (an Array), points */
static int select_faces(lua_State *L, int invert) {
    const char *display = invert ? "mesh:delete" : "mesh:select";
    strata_geo *g = strata_lua_check_mesh(L, 1);
    strata_select_opts o;
    memset(&o, 0, sizeof o);
    o.invert = invert;
    if (strata_lua_has(L, 2, "group")) {
        lua_getfield(L, 2, "group"); /* a plain list of strings: the group_names type in ops_edit.lua */
        int t = lua_gettop(L);
        size_t n = (size_t)lua_rawlen(L, t);
        /* the names live in the list (anchored on the stack); the pointer array in a userdata,
         * so an error below frees it with the rest */
        const char **names = lua_newuserdatauv(L, (n ? n : 1) * sizeof *names, 0);
        for (size_t i = 0; i < n; i++) {
            lua_rawgeti(L, t, (lua_Integer)i + 1);
            names[i] = lua_tostring(L, -1);
            lua_pop(L, 1);
            if (!names[i]) return strata_lua_error(L, "internal: %s group list", display);
        }
        o.groups = names;
        o.ngroups = n;
    }
    if (strata_lua_has(L, 2, "where")) {
        lua_getfield(L, 2, "where");
        const larray *a = strata_lua_check_array(L, -1);
        if (a->comps != 1)
            return strata_lua_error(L, "%s: option 'where' must be an Array of single numbers (a mask), got one of %d "
                                       "components",
                                    display, a->comps);
        o.mask = a->buf->data;
        o.mask_type = a->type;
        o.mask_n = a->n;
    }
    const char *points = strata_lua_get_string(L, 2, "points");
    o.per_point = points ? 1 : -1;
    o.any_point = points && strcmp(points, "any") == 0;
    strata_geo **out = strata_lua_new_geo(L);
    if (strata_mesh_select(strata_lua_ctx(L), g, &o, out)) return raise_as(L, display, invert ? "delete" : "select");
    return 1;
}

static int l_select(lua_State *L) { return select_faces(L, 0); }
static int l_delete(lua_State *L) { return select_faces(L, 1); }

/* m:group_mask(name) -> a float point Array */
static int l_group_mask(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    const char *name = luaL_checkstring(L, 2);
    larray *a = strata_lua_new_array(L);
    if (strata_mesh_group_mask(strata_lua_ctx(L), g, name, &a->buf)) return raise_as(L, "mesh:group_mask", "group_mask");
    a->n = g->npoints;
    a->comps = 1;
    a->type = STRATA_FLOAT;
    return 1;
}

void strata_lua_open_edit(lua_State *L) {
    static const luaL_Reg fns[] = {{"Geometry.transform", l_transform},
                                   {"Curve.slice", l_slice},
                                   {"Mesh.select", l_select},
                                   {"Mesh.delete", l_delete},
                                   {"Mesh.group_mask", l_group_mask},
                                   {NULL, NULL}};
    strata_lua_register(L, fns);
}
