/* Colour (report chapter 6): mesh:ambient_occlusion and mesh:light.
 * Declared in lua/strata/ops_color.lua; options arrive normalised. */
#include "lua/lstrata.h"
#include "ray/ao.h"
#include <string.h>

/* A copy of g with a new float point attribute `name`; its data in *data. */
static strata_geo **with_point_attr(lua_State *L, strata_geo *g, const char *name, float **data) {
    /* a scalar in P or N would break every later step that reads positions or normals */
    if (!strcmp(name, "P") || !strcmp(name, "N") || !strcmp(name, "uv") || !strcmp(name, "Cd"))
        strata_lua_error(L, "option 'name': '%s' is a reserved attribute (positions, normals, uv, colours); pick another name", name);
    strata_geo **out = strata_lua_new_geo(L);
    *out = strata_geo_clone(g);
    if (!*out) { strata_lua_error(L, "out of memory copying the mesh"); return NULL; }
    *data = strata_geo_add(strata_lua_ctx(L), *out, STRATA_POINT, name, STRATA_FLOAT, 1);
    if (!*data) strata_lua_raise(L);
    return out;
}

/* The `occluders` option (a mesh or a list of them, normalised to a list) into others. */
static size_t occluders(lua_State *L, const char *who, const strata_geo **others) {
    size_t nothers = 0;
    lua_getfield(L, 2, "occluders");
    if (lua_istable(L, -1)) {
        size_t n = lua_rawlen(L, -1);
        if (n > 64) strata_lua_error(L, "%s: at most 64 occluders", who);
        for (size_t i = 0; i < n; i++) {
            lua_rawgeti(L, -1, (lua_Integer)i + 1);
            others[nothers++] = strata_lua_check_mesh(L, -1);
            lua_pop(L, 1); /* the list keeps it */
        }
    } else if (!lua_isnil(L, -1)) {
        others[nothers++] = strata_lua_check_mesh(L, -1);
    }
    return nothers; /* the value stays on the stack */
}

/* Mesh.ambient_occlusion(mesh, {rays, distance, bias, seed, name, occluders}) -> mesh, {rays} */
static int l_ambient_occlusion(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    strata_ao_opts o;
    o.rays = (int)strata_lua_get_integer(L, 2, "rays");
    o.distance = (float)strata_lua_get_number(L, 2, "distance");
    o.bias = (float)strata_lua_get_number(L, 2, "bias");
    o.seed = (uint64_t)strata_lua_get_integer(L, 2, "seed");
    const char *name = strata_lua_get_string(L, 2, "name");
    const strata_geo *others[64];
    size_t nothers = occluders(L, "mesh:ambient_occlusion", others);
    float *ao = NULL;
    strata_geo **out = with_point_attr(L, g, name, &ao);
    int slot = lua_gettop(L);
    uint64_t rays = 0;
    if (strata_ambient_occlusion(strata_lua_ctx(L), g, others, nothers, &o, ao, &rays)) return strata_lua_raise(L);
    (void)out;
    strata_lua_geo_ready(L, slot);
    lua_createtable(L, 0, 1);
    lua_pushinteger(L, (lua_Integer)rays); lua_setfield(L, -2, "rays");
    return 2;
}

/* Mesh.light(mesh, {sun, shadows, distance, bias, name, occluders}) -> mesh */
static int l_light(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    float sun[3];
    strata_lua_get_vecf(L, 2, "sun", sun, 3);
    int shadows = strata_lua_get_bool(L, 2, "shadows");
    float distance = (float)strata_lua_get_number(L, 2, "distance");
    float bias = (float)strata_lua_get_number(L, 2, "bias");
    const char *name = strata_lua_get_string(L, 2, "name");
    const strata_geo *others[64];
    size_t nothers = occluders(L, "mesh:light", others);
    float *lit = NULL;
    with_point_attr(L, g, name, &lit);
    int slot = lua_gettop(L);
    if (strata_sun_light(strata_lua_ctx(L), g, others, nothers, sun, shadows, distance, bias, lit))
        return strata_lua_raise(L);
    strata_lua_geo_ready(L, slot);
    return 1;
}

void strata_lua_open_color(lua_State *L) {
    static const luaL_Reg fns[] = {{"Mesh.ambient_occlusion", l_ambient_occlusion}, {"Mesh.light", l_light}, {NULL, NULL}};
    strata_lua_register(L, fns);
}
