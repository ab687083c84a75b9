/* Engine exports (issue 13; FORMATS.md): the instance list, T3D, glTF with
 * GPU instancing and USD. Declared in lua/strata/ops_export.lua, whose Lua
 * side checks the asset table and hands these functions, per asset of the
 * points (in the points' asset order), a plain table {name, up = {x, y, z},
 * up_label, offset = {x, y, z, w}, pivot, scale_min, scale_max, unreal, udk,
 * class, root, align, mesh}. */
#include "lua/lstrata.h"
#include "geo/scatter.h"
#include "io/instances.h"
#include "io/io.h"
#include <string.h>

#define MAX_ASSETS 4096

/* The instances of `points` resolved with the assets table at index `ai`;
 * every array lives in userdata pushed on the stack (freed by the GC). */
typedef struct resolved {
    strata_instance_table t;
    strata_export_asset *assets;
    const strata_geo **meshes;
    float *pos, *q, *scale;
} resolved;

static void resolve(lua_State *L, strata_geo *p, int ai, uint64_t seed, resolved *r) {
    memset(r, 0, sizeof *r);
    int na = (int)lua_rawlen(L, ai);
    if (na < 1 || na > MAX_ASSETS) strata_lua_error(L, "internal: export assets");
    strata_asset_spec *specs = lua_newuserdatauv(L, sizeof *specs * (size_t)na, 0);
    r->assets = lua_newuserdatauv(L, sizeof *r->assets * (size_t)na, 0);
    r->meshes = lua_newuserdatauv(L, sizeof *r->meshes * (size_t)na, 0);
    for (int a = 0; a < na; a++) {
        lua_rawgeti(L, ai, a + 1);
        int t = lua_gettop(L);
        strata_export_asset *x = r->assets + a;
        x->name = strata_lua_get_string(L, t, "name");
        x->up_label = strata_lua_get_string(L, t, "up_label");
        x->align = strata_lua_get_string(L, t, "align");
        x->unreal = strata_lua_get_string(L, t, "unreal");
        x->udk = strata_lua_get_string(L, t, "udk");
        x->actor_class = strata_lua_get_string(L, t, "class");
        x->root = strata_lua_get_string(L, t, "root");
        if (!x->name) strata_lua_error(L, "internal: export asset %d has no name", a + 1);
        strata_lua_get_vec(L, t, "up", specs[a].up, 3);
        strata_lua_get_vec(L, t, "offset", specs[a].offset, 4);
        specs[a].pivot = strata_lua_get_number(L, t, "pivot");
        specs[a].scale_min = strata_lua_get_number(L, t, "scale_min");
        specs[a].scale_max = strata_lua_get_number(L, t, "scale_max");
        memcpy(x->offset, specs[a].offset, sizeof x->offset);
        x->pivot = specs[a].pivot;
        x->scale_min = specs[a].scale_min;
        x->scale_max = specs[a].scale_max;
        lua_getfield(L, t, "mesh");
        r->meshes[a] = lua_isnil(L, -1) ? NULL : strata_lua_check_mesh(L, -1);
        lua_pop(L, 1);
        lua_pop(L, 1); /* the list keeps the entry */
    }
    size_t n = p->npoints;
    r->pos = lua_newuserdatauv(L, (n ? n : 1) * 3 * sizeof(float), 0);
    r->q = lua_newuserdatauv(L, (n ? n : 1) * 4 * sizeof(float), 0);
    r->scale = lua_newuserdatauv(L, (n ? n : 1) * sizeof(float), 0);
    strata_context *ctx = strata_lua_ctx(L);
    if (strata_instances_resolve(ctx, p, specs, na, seed, r->q, r->pos, r->scale)) strata_lua_raise(L);
    const strata_attr *N = strata_geo_find(p, STRATA_POINT, "N"), *rule = strata_geo_find(p, STRATA_POINT, "rule");
    const strata_attr *id = strata_geo_find(p, STRATA_POINT, "id"), *as = strata_geo_find(p, STRATA_POINT, "asset");
    if (!N || N->type != STRATA_FLOAT || N->components != 3 || !rule || rule->type != STRATA_INT || !id ||
        id->type != STRATA_INT)
        strata_lua_error(L, "S.export: the instances need N, rule and id attributes, as S.scatter and curve:place make them");
    r->t.n = n;
    r->t.P = r->pos;
    r->t.N = N->data->data;
    r->t.q = r->q;
    r->t.scale = r->scale;
    r->t.asset = as->data->data;
    r->t.rule = rule->data->data;
    r->t.id = id->data->data;
    r->t.nassets = na;
    r->t.assets = r->assets;
}

/* The rule names at stack index ri into t (a list of strings, kept by the list). */
static void rules(lua_State *L, int ri, resolved *r) {
    int nr = (int)lua_rawlen(L, ri);
    const char **names = lua_newuserdatauv(L, sizeof *names * (size_t)(nr ? nr : 1), 0);
    for (int i = 0; i < nr; i++) {
        lua_rawgeti(L, ri, i + 1);
        names[i] = lua_tostring(L, -1);
        lua_pop(L, 1);
        if (!names[i]) strata_lua_error(L, "internal: export rule %d", i + 1);
    }
    r->t.nrules = nr;
    r->t.rules = names;
}

/* _export_instances(path, points, assets, rules, seed, format) with format
 * "json" | "t3d_udk" | "t3d_ue5" */
static int l_export_instances(lua_State *L) {
    const char *path = luaL_checkstring(L, 1);
    strata_geo *p = strata_lua_check_geo(L, 2);
    luaL_checktype(L, 3, LUA_TTABLE);
    luaL_checktype(L, 4, LUA_TTABLE);
    uint64_t seed = (uint64_t)luaL_checkinteger(L, 5);
    const char *format = luaL_checkstring(L, 6);
    strata_lua_check_write(L, !strcmp(format, "json") ? "S.export.instances" : "S.export.t3d", path);
    resolved r;
    resolve(L, p, 3, seed, &r);
    rules(L, 4, &r);
    strata_context *ctx = strata_lua_ctx(L);
    strata_status s;
    if (!strcmp(format, "json")) s = strata_write_instances_json(ctx, path, &r.t);
    else if (!strcmp(format, "t3d_udk")) s = strata_write_t3d(ctx, path, &r.t, 0);
    else if (!strcmp(format, "t3d_ue5")) s = strata_write_t3d(ctx, path, &r.t, 1);
    else return strata_lua_error(L, "internal: export format %s", format);
    if (s) return strata_lua_raise(L);
    lua_pushinteger(L, (lua_Integer)r.t.n);
    return 1;
}

/* _export_usda(path, terrain|nil, points|nil, assets, rules, seed) */
static int l_export_usda(lua_State *L) {
    const char *path = luaL_checkstring(L, 1);
    strata_geo *terrain = lua_isnil(L, 2) ? NULL : strata_lua_check_mesh(L, 2);
    strata_lua_check_write(L, "S.export.usda", path);
    strata_context *ctx = strata_lua_ctx(L);
    resolved r;
    memset(&r, 0, sizeof r);
    if (!lua_isnil(L, 3)) {
        strata_geo *p = strata_lua_check_geo(L, 3);
        luaL_checktype(L, 4, LUA_TTABLE);
        luaL_checktype(L, 5, LUA_TTABLE);
        resolve(L, p, 4, (uint64_t)luaL_checkinteger(L, 6), &r);
        rules(L, 5, &r);
    }
    if (strata_write_usda(ctx, path, terrain, &r.t, r.meshes)) return strata_lua_raise(L);
    return 0;
}

/* _export_gltf(path, terrain|nil, points|nil, assets, seed): the terrain, then
 * one instanced node per asset that has instances */
static int l_export_gltf(lua_State *L) {
    const char *path = luaL_checkstring(L, 1);
    strata_geo *terrain = lua_isnil(L, 2) ? NULL : strata_lua_check_mesh(L, 2);
    strata_lua_check_write(L, "S.export.gltf", path);
    size_t plen = strlen(path);
    if (plen < 4 || strcmp(path + plen - 4, ".glb") != 0)
        return strata_lua_error(L, "S.export.gltf: %s: the file must end in .glb (binary glTF; a .gltf would need its buffer beside it)", path);
    strata_context *ctx = strata_lua_ctx(L);
    resolved r;
    memset(&r, 0, sizeof r);
    if (!lua_isnil(L, 3)) {
        strata_geo *p = strata_lua_check_geo(L, 3);
        luaL_checktype(L, 4, LUA_TTABLE);
        resolve(L, p, 4, (uint64_t)luaL_checkinteger(L, 5), &r);
    }
    int na = r.t.nassets;
    strata_glb_item *items = lua_newuserdatauv(L, sizeof *items * (size_t)(na + 1), 0);
    strata_glb_instances *inst = lua_newuserdatauv(L, sizeof *inst * (size_t)(na ? na : 1), 0);
    size_t n = 0;
    if (terrain) { items[n].mesh = terrain; items[n].name = "terrain"; items[n].instances = NULL; n++; }
    /* per asset its instances' transforms, in instance order */
    size_t *count = lua_newuserdatauv(L, sizeof(size_t) * (size_t)(na ? na : 1), 0);
    memset(count, 0, sizeof(size_t) * (size_t)(na ? na : 1));
    for (size_t i = 0; i < r.t.n; i++) count[r.t.asset[i]]++;
    for (int a = 0; a < na; a++) {
        if (!count[a]) continue;
        if (!r.meshes[a]) return strata_lua_error(L, "internal: export asset %s has no mesh", r.assets[a].name);
        luaL_checkstack(L, 4, "S.export.gltf");
        float *T = lua_newuserdatauv(L, count[a] * 3 * sizeof(float), 0);
        float *Q = lua_newuserdatauv(L, count[a] * 4 * sizeof(float), 0);
        float *S = lua_newuserdatauv(L, count[a] * 3 * sizeof(float), 0);
        size_t k = 0;
        for (size_t i = 0; i < r.t.n; i++) {
            if (r.t.asset[i] != a) continue;
            memcpy(T + 3 * k, r.t.P + 3 * i, 12);
            memcpy(Q + 4 * k, r.t.q + 4 * i, 16);
            for (int c = 0; c < 3; c++) S[3 * k + c] = r.t.scale[i];
            k++;
        }
        inst[a].count = k;
        inst[a].translation = T;
        inst[a].rotation = Q;
        inst[a].scale = S;
        items[n].mesh = r.meshes[a];
        items[n].name = r.assets[a].name;
        items[n].instances = &inst[a];
        n++;
    }
    if (strata_glb_write_scene(ctx, path, items, n)) return strata_lua_raise(L);
    return 0;
}

/* _proxy_mesh(shape 0|1|2, width, height, {r, g, b}, {ux, uy, uz}, depth) -> mesh */
static int l_proxy_mesh(lua_State *L) {
    strata_proxy_style st;
    st.shape = (strata_proxy_shape)luaL_checkinteger(L, 1);
    st.width = (float)luaL_checknumber(L, 2);
    st.height = (float)luaL_checknumber(L, 3);
    st.depth = (float)luaL_optnumber(L, 6, 0);
    double up[3];
    for (int k = 0; k < 3; k++) {
        lua_rawgeti(L, 4, k + 1); st.colour[k] = (float)lua_tonumber(L, -1); lua_pop(L, 1);
        lua_rawgeti(L, 5, k + 1); up[k] = lua_tonumber(L, -1); lua_pop(L, 1);
    }
    strata_geo **out = strata_lua_new_geo(L);
    int slot = lua_gettop(L);
    if (strata_proxy_mesh(strata_lua_ctx(L), &st, up, out)) return strata_lua_raise(L);
    strata_lua_geo_ready(L, slot);
    return 1;
}

/* _unreal(x, y, z, qx, qy, qz, qw) -> location {x, y, z}, rotator {pitch, yaw, roll}, udk {p, y, r} (for tests) */
static int l_unreal(lua_State *L) {
    float P[3], q[4];
    for (int k = 0; k < 3; k++) P[k] = (float)luaL_checknumber(L, 1 + k);
    for (int k = 0; k < 4; k++) q[k] = (float)luaL_checknumber(L, 4 + k);
    double loc[3], rot[3];
    int32_t udk[3];
    strata_unreal_transform(P, q, loc, rot, udk);
    strata_lua_push_vec3(L, loc);
    strata_lua_push_vec3(L, rot);
    lua_createtable(L, 3, 0);
    for (int k = 0; k < 3; k++) { lua_pushinteger(L, udk[k]); lua_rawseti(L, -2, k + 1); }
    return 3;
}

void strata_lua_open_export(lua_State *L) {
    static const luaL_Reg fns[] = {{"_export_instances", l_export_instances},
                                   {"_export_usda", l_export_usda},
                                   {"_export_gltf", l_export_gltf},
                                   {"_proxy_mesh", l_proxy_mesh},
                                   {"_unreal", l_unreal},
                                   {NULL, NULL}};
    strata_lua_register(L, fns);
}
