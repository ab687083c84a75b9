/* Lua bindings for primitives and OpenSubdiv subdivision (docs/subdivision.md).
 * Their options are declared, documented and checked in lua/strata/ops_detail.lua;
 * these functions receive the registry's normalised table. */
#include "lua/lstrata.h"
#include "bridge/subdiv.h"
#include "geo/primitives.h"
#include <string.h>

/* S.box(o): o is the registry's checked table (lua/strata/ops_detail.lua) */
static int l_box(lua_State *L) {
    strata_box_opts o;
    memset(&o, 0, sizeof o);
    strata_lua_get_vecf(L, 1, "size", o.size, 3);
    strata_lua_get_vecf(L, 1, "center", o.center, 3);
    double d[3];
    strata_lua_get_vec(L, 1, "divisions", d, 3);
    for (int j = 0; j < 3; j++) o.divisions[j] = (int)d[j];
    strata_geo **out = strata_lua_new_geo(L);
    if (strata_box(strata_lua_ctx(L), &o, out)) return strata_lua_raise(L);
    return 1;
}

static int l_sphere(lua_State *L) {
    strata_sphere_opts o;
    memset(&o, 0, sizeof o);
    o.radius = (float)strata_lua_get_number(L, 1, "radius");
    strata_lua_get_vecf(L, 1, "center", o.center, 3);
    o.segments = (int)strata_lua_get_integer(L, 1, "segments");
    strata_geo **out = strata_lua_new_geo(L);
    if (strata_sphere(strata_lua_ctx(L), &o, out)) return strata_lua_raise(L);
    return 1;
}

static int l_torus(lua_State *L) {
    strata_torus_opts o;
    memset(&o, 0, sizeof o);
    o.major = (float)strata_lua_get_number(L, 1, "major");
    o.minor = strata_lua_has(L, 1, "minor") ? (float)strata_lua_get_number(L, 1, "minor") : o.major / 4;
    if (!(o.minor < o.major))
        strata_lua_error(L, "S.torus: minor (%f) must be less than major (%f)", (double)o.minor, (double)o.major);
    strata_lua_get_vecf(L, 1, "center", o.center, 3);
    o.segments = (int)strata_lua_get_integer(L, 1, "segments");
    o.rings = (int)strata_lua_get_integer(L, 1, "rings");
    strata_geo **out = strata_lua_new_geo(L);
    if (strata_torus(strata_lua_ctx(L), &o, out)) return strata_lua_raise(L);
    return 1;
}

/* mesh:subdivide(o) -> mesh, report */
static int l_subdivide(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    strata_subdiv_opts o;
    memset(&o, 0, sizeof o);
    o.levels = (int)strata_lua_get_integer(L, 2, "levels");
    if (o.levels == 0) { /* Houdini's depth 0: the mesh as it is, so a recipe needs no special case */
        strata_geo **same = strata_lua_new_geo(L);
        *same = strata_geo_clone(g);
        if (!*same) return strata_lua_error(L, "mesh:subdivide: out of memory");
        lua_createtable(L, 0, 9);
        lua_pushinteger(L, (lua_Integer)g->nfaces); lua_setfield(L, -2, "faces");
        lua_pushinteger(L, (lua_Integer)g->npoints); lua_setfield(L, -2, "points");
        lua_pushinteger(L, (lua_Integer)g->ncorners); lua_setfield(L, -2, "corners");
        lua_pushinteger(L, 0); lua_setfield(L, -2, "levels");
        lua_pushstring(L, strata_lua_get_string(L, 2, "scheme")); lua_setfield(L, -2, "scheme");
        lua_pushnumber(L, 0); lua_setfield(L, -2, "estimate_bytes");
        lua_pushnumber(L, 0); lua_setfield(L, -2, "refine_s");
        lua_pushnumber(L, 0); lua_setfield(L, -2, "build_s");
        lua_pushinteger(L, 0); lua_setfield(L, -2, "dropped");
        return 2;
    }
    if (strata_subdiv_scheme_parse(strata_lua_get_string(L, 2, "scheme"), &o.scheme))
        strata_lua_error(L, "internal: subdivide scheme");
    o.smooth_uv = strata_lua_get_bool(L, 2, "smooth_uv");
    o.corner_angle = strata_lua_get_number(L, 2, "corner_angle");
    strata_subdiv_report r;
    strata_geo **out = strata_lua_new_geo(L);
    if (strata_subdivide(strata_lua_ctx(L), g, &o, out, &r)) return strata_lua_raise(L);
    lua_createtable(L, 0, 9);
    lua_pushinteger(L, (lua_Integer)r.estimate.faces); lua_setfield(L, -2, "faces");
    lua_pushinteger(L, (lua_Integer)r.estimate.points); lua_setfield(L, -2, "points");
    lua_pushinteger(L, (lua_Integer)r.estimate.corners); lua_setfield(L, -2, "corners");
    lua_pushinteger(L, o.levels); lua_setfield(L, -2, "levels");
    lua_pushstring(L, strata_subdiv_scheme_name(o.scheme)); lua_setfield(L, -2, "scheme");
    lua_pushnumber(L, r.estimate.bytes); lua_setfield(L, -2, "estimate_bytes");
    lua_pushnumber(L, r.refine_s); lua_setfield(L, -2, "refine_s");
    lua_pushnumber(L, r.build_s); lua_setfield(L, -2, "build_s");
    lua_pushinteger(L, r.dropped); lua_setfield(L, -2, "dropped");
    return 2;
}

void strata_lua_open_detail(lua_State *L) {
    static const luaL_Reg fns[] = {
        {"S.box", l_box}, {"S.sphere", l_sphere}, {"S.torus", l_torus}, {"Mesh.subdivide", l_subdivide}, {NULL, NULL}};
    strata_lua_register(L, fns);
}
