/* Scatter (report chapter 6.2): S.scatter, curve:place, the orientation
 * refresh after a recipe's roll function, and proxy meshes for previews.
 * Declared in lua/strata/ops_scatter.lua, whose Lua side resolves rules
 * (priority order, masks through ramps into densities, asset tables, avoid
 * names) and hands these functions plain, checked tables. */
#include "lua/lstrata.h"
#include "geo/scatter.h"
#include <string.h>

#define MAX_RULES 256
#define MAX_ASSETS 4096

static strata_roll_mode roll_mode(lua_State *L, int t) {
    const char *m = strata_lua_get_string(L, t, "roll_mode");
    return m && strcmp(m, "fixed") == 0 ? STRATA_ROLL_FIXED : STRATA_ROLL_RANDOM;
}

static void push_stats(lua_State *L, const strata_scatter_stats *s) {
    lua_createtable(L, 0, 6);
    lua_pushnumber(L, s->area); lua_setfield(L, -2, "area");
    lua_pushnumber(L, s->expected); lua_setfield(L, -2, "expected");
    lua_pushinteger(L, (lua_Integer)s->candidates); lua_setfield(L, -2, "candidates");
    lua_pushinteger(L, (lua_Integer)s->removed_radius); lua_setfield(L, -2, "removed_radius");
    lua_pushinteger(L, (lua_Integer)s->removed_avoid); lua_setfield(L, -2, "removed_avoid");
    lua_pushinteger(L, (lua_Integer)s->placed); lua_setfield(L, -2, "placed");
}

/* _scatter(mesh, rules, asset_names, keep, max_instances) -> points, {stats per rule}
 * rules[i] = {name, density (Array | number), radius, avoid = {i - 1 numbers}, seed,
 *             scale_min, scale_max, align, roll_mode, roll_deg, assets = {0-based}, weights} */
static int l_scatter(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    luaL_checktype(L, 2, LUA_TTABLE);
    luaL_checktype(L, 3, LUA_TTABLE);
    luaL_checktype(L, 4, LUA_TTABLE);
    double max_instances = luaL_checknumber(L, 5);
    int nrules = (int)lua_rawlen(L, 2), nnames = (int)lua_rawlen(L, 3), nkeep = (int)lua_rawlen(L, 4);
    if (nrules < 1 || nrules > MAX_RULES) return strata_lua_error(L, "S.scatter: give 1 to %d rules", MAX_RULES);
    if (nnames < 1 || nnames > MAX_ASSETS) return strata_lua_error(L, "S.scatter: 1 to %d assets in all", MAX_ASSETS);
    /* scratch owned by Lua userdata, so an error anywhere frees it */
    strata_scatter_rule *rules = lua_newuserdatauv(L, sizeof *rules * (size_t)nrules, 0);
    const char **names = lua_newuserdatauv(L, sizeof *names * (size_t)nnames, 0);
    const char **keep = lua_newuserdatauv(L, sizeof *keep * (size_t)(nkeep + 1), 0);
    double *avoid = lua_newuserdatauv(L, sizeof(double) * (size_t)nrules * (size_t)nrules, 0);
    strata_scatter_stats *stats = lua_newuserdatauv(L, sizeof *stats * (size_t)nrules, 0);
    memset(stats, 0, sizeof *stats * (size_t)nrules);
    for (int i = 0; i < nnames; i++) {
        lua_rawgeti(L, 3, i + 1);
        names[i] = lua_tostring(L, -1); /* table 3 keeps the string */
        lua_pop(L, 1);
        if (!names[i]) return strata_lua_error(L, "internal: S.scatter asset name %d", i + 1);
    }
    for (int i = 0; i < nkeep; i++) {
        lua_rawgeti(L, 4, i + 1);
        keep[i] = lua_tostring(L, -1);
        lua_pop(L, 1);
        if (!keep[i]) return strata_lua_error(L, "internal: S.scatter keep %d", i + 1);
    }
    keep[nkeep] = NULL;
    for (int r = 0; r < nrules; r++) {
        luaL_checkstack(L, 8, "S.scatter");
        lua_rawgeti(L, 2, r + 1); /* stays on the stack: it keeps the name and the arrays alive */
        int t = lua_gettop(L);
        strata_scatter_rule *x = rules + r;
        memset(x, 0, sizeof *x);
        lua_getfield(L, t, "name");
        x->name = lua_tostring(L, -1);
        lua_pop(L, 1);
        if (!x->name) return strata_lua_error(L, "internal: S.scatter rule %d has no name", r + 1);
        lua_getfield(L, t, "density");
        if (lua_isnumber(L, -1)) { x->density_const = (float)lua_tonumber(L, -1); lua_pop(L, 1); }
        else x->density = strata_lua_point_floats(L, lua_gettop(L), g, "S.scatter", "mask"); /* may push a copy: kept */
        x->radius = strata_lua_get_number(L, t, "radius");
        x->seed = (uint64_t)strata_lua_get_integer(L, t, "seed");
        x->scale_min = (float)strata_lua_get_number(L, t, "scale_min");
        x->scale_max = (float)strata_lua_get_number(L, t, "scale_max");
        x->align = (float)strata_lua_get_number(L, t, "align");
        x->roll_mode = roll_mode(L, t);
        x->roll_deg = (float)strata_lua_get_number(L, t, "roll_deg");
        if (r > 0) strata_lua_get_vec(L, t, "avoid", avoid + (size_t)r * (size_t)nrules, r);
        x->avoid = avoid + (size_t)r * (size_t)nrules;
        lua_getfield(L, t, "assets");
        int na = lua_istable(L, -1) ? (int)lua_rawlen(L, -1) : 0;
        lua_pop(L, 1);
        if (na < 1 || na > MAX_ASSETS) return strata_lua_error(L, "internal: S.scatter rule %s assets", x->name);
        int *assets = lua_newuserdatauv(L, sizeof(int) * (size_t)na, 0);
        double *weights = lua_newuserdatauv(L, sizeof(double) * (size_t)na, 0);
        double tmp[64], *ta = na <= 64 ? tmp : lua_newuserdatauv(L, sizeof(double) * (size_t)na, 0);
        strata_lua_get_vec(L, t, "assets", ta, na);
        for (int k = 0; k < na; k++) assets[k] = (int)ta[k];
        strata_lua_get_vec(L, t, "weights", weights, na);
        x->nassets = na; x->assets = assets; x->weights = weights;
    }
    strata_geo **out = strata_lua_new_geo(L);
    int slot = lua_gettop(L);
    if (strata_scatter(strata_lua_ctx(L), g, rules, nrules, names, nnames, keep, max_instances, out, stats))
        return strata_lua_raise(L);
    strata_lua_geo_ready(L, slot);
    lua_createtable(L, nrules, 0);
    for (int r = 0; r < nrules; r++) { push_stats(L, stats + r); lua_rawseti(L, -2, r + 1); }
    return 2;
}

/* _place(curve, {spacing, offset, align, seed, scale_min, scale_max, roll_mode, roll_deg, assets = {names}, weights, name}) */
static int l_place(lua_State *L) {
    strata_geo *c = strata_lua_check_geo(L, 1);
    luaL_checktype(L, 2, LUA_TTABLE);
    strata_place_opts o;
    memset(&o, 0, sizeof o);
    o.spacing = strata_lua_get_number(L, 2, "spacing");
    strata_lua_get_vec(L, 2, "offset", o.offset, 3);
    lua_getfield(L, 2, "align");
    o.align_world = lua_tostring(L, -1) && strcmp(lua_tostring(L, -1), "world") == 0;
    lua_pop(L, 1);
    o.seed = (uint64_t)strata_lua_get_integer(L, 2, "seed");
    o.scale_min = (float)strata_lua_get_number(L, 2, "scale_min");
    o.scale_max = (float)strata_lua_get_number(L, 2, "scale_max");
    o.roll_mode = roll_mode(L, 2);
    o.roll_deg = (float)strata_lua_get_number(L, 2, "roll_deg");
    lua_getfield(L, 2, "assets");
    int na = lua_istable(L, -1) ? (int)lua_rawlen(L, -1) : 0;
    if (na < 1 || na > MAX_ASSETS) return strata_lua_error(L, "internal: curve:place assets");
    const char **names = lua_newuserdatauv(L, sizeof *names * (size_t)na, 0);
    for (int k = 0; k < na; k++) {
        lua_rawgeti(L, -2, k + 1);
        names[k] = lua_tostring(L, -1);
        lua_pop(L, 1);
        if (!names[k]) return strata_lua_error(L, "internal: curve:place asset %d", k + 1);
    }
    double *weights = lua_newuserdatauv(L, sizeof(double) * (size_t)na, 0);
    strata_lua_get_vec(L, 2, "weights", weights, na);
    o.nassets = na; o.weights = weights;
    lua_getfield(L, 2, "name");
    const char *rule = lua_tostring(L, -1);
    if (!rule) return strata_lua_error(L, "internal: curve:place name");
    strata_geo **out = strata_lua_new_geo(L);
    int slot = lua_gettop(L);
    if (strata_place_along(strata_lua_ctx(L), c, &o, rule, names, out)) return strata_lua_raise(L);
    strata_lua_geo_ready(L, slot);
    return 1;
}

/* _orient(points) -> a copy with orient recomputed from up and roll */
static int l_orient(lua_State *L) {
    strata_geo *p = strata_lua_check_geo(L, 1);
    strata_geo **out = strata_lua_new_geo(L);
    int slot = lua_gettop(L);
    *out = strata_geo_clone(p);
    if (!*out) return strata_lua_error(L, "out of memory copying the points");
    if (strata_scatter_orient(strata_lua_ctx(L), *out)) return strata_lua_raise(L);
    strata_lua_geo_ready(L, slot);
    return 1;
}

/* _proxies(points, {{shape = 0|1|2, width, height, colour = {r, g, b}}, ...}) -> mesh */
static int l_proxies(lua_State *L) {
    strata_geo *p = strata_lua_check_geo(L, 1);
    luaL_checktype(L, 2, LUA_TTABLE);
    int n = (int)lua_rawlen(L, 2);
    if (n < 1 || n > MAX_ASSETS) return strata_lua_error(L, "internal: proxies styles");
    strata_proxy_style *st = lua_newuserdatauv(L, sizeof *st * (size_t)n, 0);
    for (int i = 0; i < n; i++) {
        lua_rawgeti(L, 2, i + 1);
        int t = lua_gettop(L);
        st[i].shape = (strata_proxy_shape)(int)strata_lua_get_number(L, t, "shape");
        st[i].width = (float)strata_lua_get_number(L, t, "width");
        st[i].height = (float)strata_lua_get_number(L, t, "height");
        st[i].depth = (float)strata_lua_get_number(L, t, "depth");
        double col[3];
        strata_lua_get_vec(L, t, "colour", col, 3);
        for (int k = 0; k < 3; k++) st[i].colour[k] = (float)col[k];
        lua_pop(L, 1);
    }
    strata_geo **out = strata_lua_new_geo(L);
    int slot = lua_gettop(L);
    if (strata_scatter_proxies(strata_lua_ctx(L), p, st, n, out)) return strata_lua_raise(L);
    strata_lua_geo_ready(L, slot);
    return 1;
}

/* _merge_instances({points...}) -> points */
static int l_merge_instances(lua_State *L) {
    luaL_checktype(L, 1, LUA_TTABLE);
    int n = (int)lua_rawlen(L, 1);
    if (n < 1 || n > 4096) return strata_lua_error(L, "S.merge_instances: give 1 to 4096 point clouds");
    const strata_geo **in = lua_newuserdatauv(L, sizeof *in * (size_t)n, 0);
    for (int i = 0; i < n; i++) {
        lua_rawgeti(L, 1, i + 1);
        in[i] = strata_lua_check_geo(L, -1);
        lua_pop(L, 1); /* the list keeps it */
    }
    strata_geo **out = strata_lua_new_geo(L);
    int slot = lua_gettop(L);
    if (strata_points_merge(strata_lua_ctx(L), in, (size_t)n, out)) return strata_lua_raise(L);
    strata_lua_geo_ready(L, slot);
    return 1;
}

/* _keep_instances(points, Array of 0 / non-zero per point) -> points */
static int l_keep_instances(lua_State *L) {
    strata_geo *p = strata_lua_check_geo(L, 1);
    const float *k = strata_lua_point_floats(L, 2, p, "points:keep", "mask");
    unsigned char *keep = lua_newuserdatauv(L, p->npoints ? p->npoints : 1, 0);
    for (size_t i = 0; i < p->npoints; i++) keep[i] = k[i] != 0;
    strata_geo **out = strata_lua_new_geo(L);
    int slot = lua_gettop(L);
    if (strata_points_keep(strata_lua_ctx(L), p, keep, out)) return strata_lua_raise(L);
    strata_lua_geo_ready(L, slot);
    return 1;
}

void strata_lua_open_scatter(lua_State *L) {
    static const luaL_Reg fns[] = {{"_scatter", l_scatter},
                                   {"_place", l_place},
                                   {"_orient", l_orient},
                                   {"_proxies", l_proxies},
                                   {"_merge_instances", l_merge_instances},
                                   {"_keep_instances", l_keep_instances},
                                   {NULL, NULL}};
    strata_lua_register(L, fns);
}
