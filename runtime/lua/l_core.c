/* The raw C module "strata.core": constructors, loading, hashing, random
 * numbers. lua/strata/init.lua wraps it into the friendly API. */
#define _POSIX_C_SOURCE 200809L /* getrusage */
#include "lua/lstrata.h"
#include "io/io.h"
#include "io/json.h"
#include "ray/ray.h"
#include "geo/primitives.h"
#include "bridge/subdiv.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <errno.h>
#include <sys/stat.h>
#include <sys/resource.h>

int strata_lua_array_new(lua_State *L);
void strata_lua_push_saved(lua_State *L);

/* S.grid(o), S.heightmap(o): o is the registry's checked table (lua/strata/ops_core.lua) */
static int l_grid(lua_State *L) {
    strata_grid_opts o;
    memset(&o, 0, sizeof o);
    double cells[2];
    strata_lua_get_vecf(L, 1, "size", o.size, 2);
    strata_lua_get_vec(L, 1, "cells", cells, 2);
    o.cells[0] = (int)cells[0];
    o.cells[1] = (int)cells[1];
    strata_lua_get_vecf(L, 1, "center", o.center, 3);
    strata_geo **out = strata_lua_new_geo(L);
    if (strata_grid(strata_lua_ctx(L), &o, out)) return strata_lua_raise(L);
    return 1;
}

static int l_heightmap(lua_State *L) {
    const char *path = strata_lua_get_string(L, 1, "path");
    strata_lua_check_read(L, "S.heightmap", path);
    strata_heightmap_opts o;
    memset(&o, 0, sizeof o);
    strata_lua_get_vecf(L, 1, "size", o.size, 2);
    strata_lua_get_vecf(L, 1, "height", o.height, 2);
    strata_lua_get_vecf(L, 1, "center", o.center, 3);
    strata_geo **out = strata_lua_new_geo(L);
    if (strata_heightmap_png(strata_lua_ctx(L), path, &o, out))
        return strata_lua_error(L, "S.heightmap: %s", strata_last_error(strata_lua_ctx(L)));
    return 1;
}

/* Fills a new geometry of a kind, in the userdata slot on top of the stack,
 * from the registry-checked list of {x, y, z} at idx (finite numbers, plain tables). */
static strata_geo *points_into(lua_State *L, int idx, strata_geo_kind kind, const char *what) {
    lua_Integer n = (lua_Integer)lua_rawlen(L, idx);
    if (n > (1 << 26)) strata_lua_error(L, "%s: %d points is too many to pass as a table", what, (int)n);
    strata_geo **slot = lua_touserdata(L, -1);
    *slot = strata_geo_new(kind, (size_t)n);
    if (!*slot) strata_lua_error(L, "%s: out of memory", what);
    float *P = strata_geo_P_write(*slot);
    for (lua_Integer i = 1; i <= n; i++) {
        lua_rawgeti(L, idx, i);
        for (int k = 0; k < 3; k++) {
            lua_rawgeti(L, -1, k + 1);
            P[3 * (i - 1) + k] = (float)lua_tonumber(L, -1);
            lua_pop(L, 1);
        }
        lua_pop(L, 1);
    }
    strata_lua_geo_ready(L, -1);
    return *slot;
}

/* S.mesh(o): o.points a checked point list, o.faces a checked list of plain
 * lists of whole numbers >= 1, 3 or more each (lua/strata/ops_core.lua) */
static int l_mesh(lua_State *L) {
    lua_getfield(L, 1, "points");
    int pt = lua_gettop(L);
    lua_getfield(L, 1, "faces");
    int ft = lua_gettop(L);
    strata_lua_new_geo(L);
    strata_geo *g = points_into(L, pt, STRATA_MESH, "S.mesh");
    lua_Integer nf = (lua_Integer)lua_rawlen(L, ft);
    size_t nc = 0;
    for (lua_Integer f = 1; f <= nf; f++) {
        lua_rawgeti(L, ft, f);
        nc += lua_rawlen(L, -1);
        lua_pop(L, 1);
    }
    uint32_t *fs = lua_newuserdatauv(L, ((size_t)nf + 1) * 4, 0);
    uint32_t *cp = lua_newuserdatauv(L, (nc ? nc : 1) * 4, 0);
    size_t c = 0;
    fs[0] = 0;
    for (lua_Integer f = 1; f <= nf; f++) {
        lua_rawgeti(L, ft, f);
        lua_Integer m = (lua_Integer)lua_rawlen(L, -1);
        for (lua_Integer k = 1; k <= m; k++) {
            lua_rawgeti(L, -1, k);
            lua_Integer p = lua_tointeger(L, -1);
            if (p < 1 || (size_t)p > g->npoints)
                strata_lua_error(L, "S.mesh: face %d corner %d refers to point %d of %d", (int)f, (int)k, (int)p,
                                 (int)g->npoints);
            cp[c++] = (uint32_t)(p - 1);
            lua_pop(L, 1);
        }
        fs[f] = (uint32_t)c;
        lua_pop(L, 1);
    }
    if (strata_geo_set_faces(strata_lua_ctx(L), g, (size_t)nf, fs, cp, nc)) return strata_lua_raise(L);
    lua_pop(L, 2);
    return 1;
}

/* S.points(o), S.curve(o): o.points checked; a curve has 2 or more (3 when closed) */
static int l_points(lua_State *L) {
    lua_getfield(L, 1, "points");
    strata_lua_new_geo(L);
    points_into(L, 2, STRATA_POINTS, "S.points");
    return 1;
}

static int l_curve(lua_State *L) {
    int closed = strata_lua_get_bool(L, 1, "closed");
    lua_getfield(L, 1, "points");
    strata_lua_new_geo(L);
    strata_geo *g = points_into(L, 2, STRATA_CURVE, "S.curve");
    g->closed = closed;
    return 1;
}

/* S.load(path): path checked and resolved against the recipe's folder */
static int l_load(lua_State *L) {
    const char *path = luaL_checkstring(L, 1);
    strata_lua_check_read(L, "S.load", path);
    strata_geo **out = strata_lua_new_geo(L);
    if (strata_load(strata_lua_ctx(L), path, out)) return strata_lua_error(L, "S.load: %s", strata_last_error(strata_lua_ctx(L)));
    strata_lua_geo_ready(L, -1);
    return 1;
}

/* A JSON value as Lua: objects as tables, arrays as lists, null as nil
 * (so an array's nulls leave holes), numbers as floats or integers. */
static void push_json(lua_State *L, const strata_json *v) {
    /* depth is bounded by the parser (STRATA_JSON_MAX_DEPTH) */
    luaL_checkstack(L, 4, "S.load_json");
    switch (v->type) {
    case STRATA_JSON_NULL: lua_pushnil(L); break;
    case STRATA_JSON_BOOL: lua_pushboolean(L, v->boolean); break;
    case STRATA_JSON_NUMBER:
        if (v->number == floor(v->number) && fabs(v->number) < 9007199254740992.0) lua_pushinteger(L, (lua_Integer)v->number);
        else lua_pushnumber(L, v->number);
        break;
    case STRATA_JSON_STRING: lua_pushlstring(L, v->string, v->length); break;
    case STRATA_JSON_ARRAY:
        lua_createtable(L, (int)(v->length < 1u << 24 ? v->length : 0), 0);
        for (size_t i = 0; i < v->length; i++) { push_json(L, &v->items[i]); lua_rawseti(L, -2, (lua_Integer)i + 1); }
        break;
    case STRATA_JSON_OBJECT:
        lua_createtable(L, 0, (int)(v->length < 1u << 24 ? v->length : 0));
        for (size_t i = 0; i < v->length; i++) { push_json(L, &v->items[i]); lua_setfield(L, -2, v->keys[i]); }
        break;
    }
}

typedef struct json_box { strata_json *doc; unsigned char *text; } json_box;
static int json_box_gc(lua_State *L) {
    json_box *b = lua_touserdata(L, 1);
    strata_json_free(b->doc); strata_free(b->text);
    b->doc = NULL; b->text = NULL;
    return 0;
}

/* S.load_json(path) -> table: the file parsed; errors name the file and offset */
static int l_load_json(lua_State *L) {
    const char *path = luaL_checkstring(L, 1);
    strata_lua_check_read(L, "S.load_json", path);
    json_box *b = lua_newuserdatauv(L, sizeof *b, 0);
    b->doc = NULL; b->text = NULL;
    lua_createtable(L, 0, 1);
    lua_pushcfunction(L, json_box_gc);
    lua_setfield(L, -2, "__gc");
    lua_setmetatable(L, -2);
    strata_context *ctx = strata_lua_ctx(L);
    size_t len = 0;
    if (strata_read_file(ctx, path, (size_t)1 << 31, &b->text, &len)) return strata_lua_error(L, "S.load_json: %s", strata_last_error(ctx));
    if (strata_json_parse(ctx, path, (const char *)b->text, len, 0, &b->doc))
        return strata_lua_error(L, "S.load_json: %s", strata_last_error(ctx));
    push_json(L, b->doc);
    return 1;
}

/* ---- content hash of Lua values: tables by sorted keys, so the hash never
 * depends on table iteration order ---- */
static int key_less(lua_State *L, int a, int b) {
    int ta = lua_type(L, a), tb = lua_type(L, b);
    if (ta != tb) return ta < tb;
    if (ta == LUA_TNUMBER) return lua_tonumber(L, a) < lua_tonumber(L, b);
    if (ta == LUA_TSTRING) return strcmp(lua_tostring(L, a), lua_tostring(L, b)) < 0;
    if (ta == LUA_TBOOLEAN) return !lua_toboolean(L, a) && lua_toboolean(L, b);
    return 0;
}

static void hash_value(lua_State *L, strata_hasher *h, int idx, int depth) {
    idx = lua_absindex(L, idx);
    if (depth > 64) strata_lua_error(L, "hash: value nested deeper than 64 levels (a cycle?)");
    /* each level holds a keys table, a key and a value on the stack */
    luaL_checkstack(L, 6, "hash: value nested too deeply");
    int t = lua_type(L, idx);
    strata_hash_u64(h, (uint64_t)t);
    switch (t) {
    case LUA_TNIL: break;
    case LUA_TBOOLEAN: strata_hash_u64(h, (uint64_t)lua_toboolean(L, idx)); break;
    case LUA_TNUMBER:
        if (lua_isinteger(L, idx)) { strata_hash_u64(h, 1); strata_hash_u64(h, (uint64_t)lua_tointeger(L, idx)); }
        else { double d = lua_tonumber(L, idx); strata_hash_u64(h, 2); strata_hash_update(h, &d, 8); }
        break;
    case LUA_TSTRING: {
        size_t n;
        const char *s = lua_tolstring(L, idx, &n);
        strata_hash_u64(h, n);
        strata_hash_update(h, s, n);
        break;
    }
    case LUA_TTABLE: {
        /* collect keys, sort them with insertion into a Lua array (stable, deterministic) */
        lua_newtable(L);
        int keys = lua_gettop(L), n = 0;
        lua_pushnil(L);
        while (lua_next(L, idx)) {
            lua_pop(L, 1);
            int kt = lua_type(L, -1);
            if (kt != LUA_TNUMBER && kt != LUA_TSTRING && kt != LUA_TBOOLEAN)
                strata_lua_error(L, "hash: table keys must be numbers, strings or booleans");
            lua_pushvalue(L, -1);
            lua_rawseti(L, keys, ++n);
        }
        for (int i = 2; i <= n; i++)
            for (int j = i; j > 1; j--) {
                lua_rawgeti(L, keys, j);
                lua_rawgeti(L, keys, j - 1);
                int less = key_less(L, -2, -1);
                if (less) { lua_rawseti(L, keys, j); lua_rawseti(L, keys, j - 1); }
                else { lua_pop(L, 2); break; }
            }
        strata_hash_u64(h, (uint64_t)n);
        for (int i = 1; i <= n; i++) {
            lua_rawgeti(L, keys, i);
            hash_value(L, h, -1, depth + 1);
            lua_rawget(L, idx);
            hash_value(L, h, -1, depth + 1);
            lua_pop(L, 1);
        }
        lua_pop(L, 1);
        break;
    }
    case LUA_TUSERDATA: {
        if (luaL_testudata(L, idx, STRATA_ARRAY_MT)) {
            larray *a = strata_lua_check_array(L, idx);
            strata_hash_u64(h, a->n * 8 + (uint64_t)a->comps);
            strata_hash_u64(h, (uint64_t)a->type); /* int and float zeros differ */
            strata_hash_update(h, a->buf->data, a->buf->bytes);
        } else if (luaL_testudata(L, idx, STRATA_VOLUME_MT)) {
            const strata_volume *v = ((lvolume *)lua_touserdata(L, idx))->v;
            uint64_t vh;
            if (!v) strata_lua_error(L, "hash: released strata.Volume");
            if (strata_volume_hash(strata_lua_ctx(L), v, &vh) != STRATA_OK) strata_lua_raise(L);
            strata_hash_u64(h, vh);
        } else {
            uint64_t gh;
            if (strata_geo_hash(strata_lua_ctx(L), strata_lua_check_geo(L, idx), &gh) != STRATA_OK) strata_lua_raise(L);
            strata_hash_u64(h, gh);
        }
        break;
    }
    default: strata_lua_error(L, "hash: cannot hash a %s", lua_typename(L, t));
    }
}

static int l_hash(lua_State *L) {
    strata_hasher h;
    strata_hash_init(&h, 0);
    hash_value(L, &h, 1, 0);
    strata_lua_push_hash(L, strata_hash_final(&h));
    return 1;
}

/* rng(seed, stream_name_or_number, index) -> float in [0, 1) */
static int l_rng(lua_State *L) {
    uint64_t seed = (uint64_t)luaL_checkinteger(L, 1);
    uint64_t stream = lua_type(L, 2) == LUA_TSTRING ? strata_rng_stream(lua_tostring(L, 2)) : (uint64_t)luaL_checkinteger(L, 2);
    uint64_t index = (uint64_t)luaL_checkinteger(L, 3);
    lua_pushnumber(L, strata_rng_double(seed, stream, index));
    return 1;
}

static int l_threads(lua_State *L) { lua_pushinteger(L, strata_context_threads(strata_lua_ctx(L))); return 1; }
static int l_now(lua_State *L) { lua_pushnumber(L, strata_now()); return 1; }

/* peak_memory() -> bytes: the process's peak resident set so far (getrusage
 * ru_maxrss, which Linux reports in KiB). For benchmarks: run one measurement
 * per process, since the peak never goes down. */
static int l_peak_memory(lua_State *L) {
    struct rusage ru;
    if (getrusage(RUSAGE_SELF, &ru) != 0) return strata_lua_error(L, "peak_memory: getrusage failed");
    lua_pushinteger(L, (lua_Integer)ru.ru_maxrss * 1024);
    return 1;
}

/* preview(path, meshes, opts) -> {target = {x, y, z}, distance = d[, range = {lo, hi}]}:
 * opts is the registry's checked table of S.preview's options
 * (lua/strata/init.lua); angles are used as given, 0 too; the optional ones
 * (target, distance, sun, false_colour, range) are nil when absent. The result
 * is what the renderer chose, for the log. */
static int l_preview(lua_State *L) {
    const char *path = luaL_checkstring(L, 1);
    luaL_checktype(L, 2, LUA_TTABLE);
    luaL_checktype(L, 3, LUA_TTABLE);
    strata_lua_check_write(L, "preview", path);
    lua_Integer n = luaL_len(L, 2);
    if (n > 1024) strata_lua_error(L, "preview: at most 1024 meshes");
    const strata_geo *meshes[1024];
    for (lua_Integer i = 1; i <= n; i++) {
        lua_rawgeti(L, 2, i);
        if (!luaL_testudata(L, -1, STRATA_MESH_MT))
            strata_lua_error(L, "preview: item %d is a %s, not a strata.Mesh", (int)i, luaL_typename(L, -1));
        meshes[i - 1] = strata_lua_check_geo(L, -1);
        lua_pop(L, 1); /* still referenced by the table */
    }
    strata_preview_opts o = {0};
    strata_preview_info info;
    memset(&info, 0, sizeof info);
    o.width = (int)strata_lua_get_integer(L, 3, "width");
    o.height = (int)strata_lua_get_integer(L, 3, "height");
    o.azimuth_deg = (float)strata_lua_get_number(L, 3, "azimuth");
    o.elevation_deg = (float)strata_lua_get_number(L, 3, "elevation");
    o.use_colour = strata_lua_get_bool(L, 3, "colour");
    o.angles_given = 1;
    const char *view = strata_lua_get_string(L, 3, "view");
    o.view = view && strcmp(view, "map") == 0 ? STRATA_PREVIEW_MAP : STRATA_PREVIEW_PERSPECTIVE;
    o.fov_deg = (float)strata_lua_get_number(L, 3, "fov");
    if (strata_lua_has(L, 3, "target")) {
        o.target_given = 1;
        strata_lua_get_vecf(L, 3, "target", o.target, 3);
    }
    if (strata_lua_has(L, 3, "distance")) o.distance = (float)strata_lua_get_number(L, 3, "distance");
    if (strata_lua_has(L, 3, "sun")) {
        float sun[2];
        strata_lua_get_vecf(L, 3, "sun", sun, 2);
        o.sun_given = 1;
        o.sun_azimuth_deg = sun[0];
        o.sun_elevation_deg = sun[1];
    }
    o.exposure = (float)strata_lua_get_number(L, 3, "exposure");
    o.ao = strata_lua_get_string(L, 3, "ao");
    if (!o.ao) o.ao = "";
    o.sky_rays = (int)strata_lua_get_integer(L, 3, "sky_rays");
    o.false_colour = strata_lua_get_string(L, 3, "false_colour");
    if (strata_lua_has(L, 3, "range")) {
        o.range_given = 1;
        strata_lua_get_vecf(L, 3, "range", o.range, 2);
    }
    o.info = &info;
    if (strata_preview_png(strata_lua_ctx(L), meshes, (size_t)n, &o, path)) return strata_lua_raise(L);
    lua_createtable(L, 0, 3);
    lua_createtable(L, 3, 0);
    for (int k = 0; k < 3; k++) {
        lua_pushnumber(L, info.target[k]);
        lua_rawseti(L, -2, k + 1);
    }
    lua_setfield(L, -2, "target");
    lua_pushnumber(L, info.distance);
    lua_setfield(L, -2, "distance");
    if (o.false_colour) {
        lua_createtable(L, 2, 0);
        lua_pushnumber(L, info.range[0]);
        lua_rawseti(L, -2, 1);
        lua_pushnumber(L, info.range[1]);
        lua_rawseti(L, -2, 2);
        lua_setfield(L, -2, "range");
    }
    return 1;
}

/* run() -> the host's settings for this run (recipe, out, staging, overrides, ...) */
static int l_run(lua_State *L) {
    if (lua_getfield(L, LUA_REGISTRYINDEX, "strata.run") != LUA_TTABLE) {
        lua_pop(L, 1);
        lua_newtable(L);
    }
    return 1;
}

/* mkdirs(path): creates a folder and its parents */
static int l_mkdirs(lua_State *L) {
    char buf[4096];
    const char *path = luaL_checkstring(L, 1);
    if (!*path) strata_lua_error(L, "mkdirs: empty path");
    strata_lua_check_write(L, "mkdirs", path);
    if (snprintf(buf, sizeof buf, "%s", path) >= (int)sizeof buf) strata_lua_error(L, "path too long: %s", path);
    for (char *p = buf + 1; ; p++) {
        if (*p == '/' || !*p) {
            char c = *p;
            *p = 0;
            if (mkdir(buf, 0777) != 0 && errno != EEXIST) strata_lua_error(L, "cannot create folder %s: %s", buf, strerror(errno));
            *p = c;
            if (!c) break;
        }
    }
    return 0;
}

static int l_saved(lua_State *L) { strata_lua_push_saved(L); return 1; }

/* where() -> "file:line" of the calling recipe line (for messages from Lua code) */
static int l_where(lua_State *L) { strata_lua_where(L); return 1; }

/* error(msg): raises msg prefixed with the recipe's file:line */
static int l_error(lua_State *L) { return strata_lua_error(L, "%s", luaL_checkstring(L, 1)); }

static int l_warn(lua_State *L) {
    strata_lua_where(L);
    strata_warn(strata_lua_ctx(L), "%s: %s", lua_tostring(L, -1), luaL_checkstring(L, 1));
    return 0;
}

int luaopen_strata_core(lua_State *L) {
    /* internal: used by lua/strata (and benchmarks), not part of S */
    static const luaL_Reg fns[] = {
        {"threads", l_threads}, {"now", l_now}, {"peak_memory", l_peak_memory}, {"preview", l_preview}, {"saved", l_saved}, {"where", l_where}, {"error", l_error},
        {"warn", l_warn}, {"run", l_run}, {"typeof", strata_lua_typeof}, {"set_methods", strata_lua_set_methods}, {"abspath", strata_lua_abspath}, {"_retain", strata_lua_retain}, {"mkdirs", l_mkdirs}, {NULL, NULL}};
    luaL_newlib(L, fns);
    strata_lua_open_array(L); /* Array.*: lua/strata/ops_array.lua */
    /* the geometry methods go into this table (Geometry.*, Mesh.*: lua/strata/ops_geo.lua) */
    strata_lua_open_geo(L);
    /* declared in lua/strata/ops_core.lua */
    static const luaL_Reg ops[] = {
        {"S.grid", l_grid}, {"S.heightmap", l_heightmap}, {"S.mesh", l_mesh}, {"S.points", l_points},
        {"S.curve", l_curve}, {"S.load", l_load}, {"S.load_json", l_load_json}, {"S.array", strata_lua_array_new}, {"S.hash", l_hash},
        {"S.rng", l_rng}, {"S.threads", l_threads}, {NULL, NULL}};
    strata_lua_register(L, ops);
    /* the volume bindings go into this table (S.volume.*, Volume.*) */
    strata_lua_open_volume(L);
    /* each family of operations registers its functions in this table under
     * their implementation names ("Mesh.crop", "S.stamp") */
    strata_lua_open_curve(L);
    strata_lua_open_rays(L);
    strata_lua_open_surface(L);
    strata_lua_open_noise(L);
    strata_lua_open_detail(L);
    strata_lua_open_edit(L);
    strata_lua_open_game(L);
    strata_lua_open_color(L);
    strata_lua_open_attr(L);
    strata_lua_open_image(L);
    strata_lua_open_scatter(L);
    strata_lua_open_export(L);
    strata_lua_open_tiles(L);
    strata_lua_open_carve(L);
    strata_lua_open_cache(L);
    lua_pushliteral(L, STRATA_VERSION);
    lua_setfield(L, -2, "version");
    /* C limits the registry's declarations quote (lua/strata/ops_*.lua) */
    lua_createtable(L, 0, 4);
    lua_pushinteger(L, STRATA_PRIM_MAX_DIVISIONS); lua_setfield(L, -2, "prim_max_divisions");
    lua_pushinteger(L, STRATA_SUBDIV_MAX_LEVELS); lua_setfield(L, -2, "subdiv_max_levels");
    lua_setfield(L, -2, "limits");
    return 1;
}
