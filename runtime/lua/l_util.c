/* Context lookup, recipe-located errors, and the getters and helpers the registry's bindings use. */
#define _DEFAULT_SOURCE /* realpath */
#include "lua/lstrata.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char CTX_KEY = 'c';

strata_context *strata_lua_ctx(lua_State *L) {
    lua_rawgetp(L, LUA_REGISTRYINDEX, &CTX_KEY);
    strata_context *c = lua_touserdata(L, -1);
    lua_pop(L, 1);
    return c;
}

void strata_lua_set_ctx(lua_State *L, strata_context *ctx) {
    lua_pushlightuserdata(L, ctx);
    lua_rawsetp(L, LUA_REGISTRYINDEX, &CTX_KEY);
}

/* A frame belongs to the user when it is Lua code outside the embedded
 * library (whose chunk names start with "@lua/strata/"). */
static int user_frame(lua_Debug *ar) {
    return ar->currentline > 0 && strncmp(ar->source, "@lua/strata/", 12) != 0 && ar->source[0] == '@';
}

/* Pushes "file:line" of the innermost user frame; returns 1 when the recipe
 * reached the operation through a tail call (`return op{...}`), which Lua does
 * not keep: the line is then where the enclosing function was called. */
static int where_tail(lua_State *L) {
    lua_Debug ar;
    int tail = 0;
    for (int level = 1; lua_getstack(L, level, &ar); level++) {
        lua_getinfo(L, "Slt", &ar);
        if (user_frame(&ar)) {
            lua_pushfstring(L, "%s:%d", ar.source + 1, ar.currentline);
            return tail;
        }
        /* the registry's wrapper is what a recipe calls; entered by a tail
         * call, the recipe's calling frame is gone (tail calls inside the
         * library, wrapper to binding, do not count) */
        if (ar.istailcall && strcmp(ar.source, "@lua/strata/registry.lua") == 0) tail = 1;
    }
    lua_pushliteral(L, "?");
    return 0;
}

void strata_lua_where(lua_State *L) { where_tail(L); }

int strata_lua_error(lua_State *L, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    int tail = where_tail(L);
    lua_pushliteral(L, ": ");
    lua_pushvfstring(L, fmt, ap);
    va_end(ap);
    if (tail) lua_pushliteral(L, " (the line of a function that called it with `return ...`: Lua keeps no line for a tail call)");
    lua_concat(L, 3 + tail);
    if (strstr(lua_tostring(L, -1), "nan")) { /* "NaN", never "-nan" (lua_pushfstring's %f is printf's) */
        size_t n;
        const char *m = lua_tolstring(L, -1, &n);
        char *copy = malloc(n + 1);
        if (copy) {
            memcpy(copy, m, n + 1);
            strata_spell_nan(copy);
            lua_pushstring(L, copy);
            free(copy);
            lua_replace(L, -2);
        }
    }
    /* the staging folder is the host's business: messages name the output
     * folder the user will look in, also when a recipe catches them (pcall) */
    if (lua_getfield(L, LUA_REGISTRYINDEX, "strata.run") == LUA_TTABLE) {
        lua_getfield(L, -1, "staging");
        lua_getfield(L, -2, "out");
        const char *staging = lua_tostring(L, -2), *out = lua_tostring(L, -1);
        if (staging && out && *staging && strstr(lua_tostring(L, -4), staging)) {
            luaL_gsub(L, lua_tostring(L, -4), staging, out);
            lua_replace(L, -5);
        }
        lua_pop(L, 2);
    }
    lua_pop(L, 1);
    return lua_error(L);
}

int strata_lua_raise(lua_State *L) {
    strata_context *ctx = strata_lua_ctx(L);
    const char *m = strata_last_error(ctx);
    return strata_lua_error(L, "%s", m && *m ? m : strata_status_name(strata_last_status(ctx)));
}

void strata_lua_push_hash(lua_State *L, uint64_t h) {
    char buf[32];
    snprintf(buf, sizeof buf, "%016llx", (unsigned long long)h);
    lua_pushstring(L, buf);
}

void strata_lua_push_vec3(lua_State *L, const double v[3]) {
    lua_createtable(L, 3, 0);
    for (int k = 0; k < 3; k++) { lua_pushnumber(L, v[k]); lua_rawseti(L, -2, k + 1); }
}

/* ---- getters for the registry's normalised option tables ---- */
static int getf(lua_State *L, int idx, const char *name, int type, const char *tname) {
    int t = lua_getfield(L, idx, name);
    if (t != type)
        strata_lua_error(L, "internal: option '%s' should reach C as a %s, got %s (declaration and binding disagree)",
                         name, tname, lua_typename(L, t));
    return t;
}

double strata_lua_get_number(lua_State *L, int idx, const char *name) {
    getf(L, idx, name, LUA_TNUMBER, "number");
    double v = lua_tonumber(L, -1);
    lua_pop(L, 1);
    return v;
}

lua_Integer strata_lua_get_integer(lua_State *L, int idx, const char *name) {
    getf(L, idx, name, LUA_TNUMBER, "integer");
    int ok;
    lua_Integer v = lua_tointegerx(L, -1, &ok);
    if (!ok) strata_lua_error(L, "internal: option '%s' should reach C as an integer", name);
    lua_pop(L, 1);
    return v;
}

int strata_lua_get_bool(lua_State *L, int idx, const char *name) {
    getf(L, idx, name, LUA_TBOOLEAN, "boolean");
    int v = lua_toboolean(L, -1);
    lua_pop(L, 1);
    return v;
}

const char *strata_lua_get_string(lua_State *L, int idx, const char *name) {
    int t = lua_getfield(L, idx, name);
    if (t == LUA_TNIL) { lua_pop(L, 1); return NULL; }
    if (t != LUA_TSTRING) strata_lua_error(L, "internal: option '%s' should reach C as a string", name);
    const char *s = lua_tostring(L, -1);
    lua_pop(L, 1); /* still referenced by the options table, which the caller holds */
    return s;
}

void strata_lua_get_vec(lua_State *L, int idx, const char *name, double *out, int n) {
    getf(L, idx, name, LUA_TTABLE, "table");
    for (int i = 0; i < n; i++) {
        if (lua_rawgeti(L, -1, i + 1) != LUA_TNUMBER)
            strata_lua_error(L, "internal: option '%s' should reach C as %d numbers", name, n);
        out[i] = lua_tonumber(L, -1);
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
}

void strata_lua_get_vecf(lua_State *L, int idx, const char *name, float *out, int n) {
    double d[16];
    if (n > 16) strata_lua_error(L, "internal: option '%s': too many components", name);
    strata_lua_get_vec(L, idx, name, d, n);
    for (int i = 0; i < n; i++) out[i] = (float)d[i];
}

int strata_lua_has(lua_State *L, int idx, const char *name) {
    int t = lua_getfield(L, idx, name);
    lua_pop(L, 1);
    return t != LUA_TNIL;
}

void strata_lua_register(lua_State *L, const luaL_Reg *fns) {
    for (; fns->name; fns++) {
        if (lua_getfield(L, -1, fns->name) != LUA_TNIL)
            luaL_error(L, "strata.core: '%s' is registered twice", fns->name);
        lua_pop(L, 1);
        lua_pushcfunction(L, fns->func);
        lua_setfield(L, -2, fns->name);
    }
}

/* the userdata kinds the registry knows, by metatable */
static const char *const kind_mts[] = {STRATA_MESH_MT, STRATA_POINTS_MT, STRATA_CURVE_MT, STRATA_VOLUME_MT,
                                       STRATA_ARRAY_MT};
static const char *const kind_names[] = {"Mesh", "Points", "Curve", "Volume", "Array", NULL};

/* typeof(v) -> "Mesh", "Points", "Curve", "Volume", "Array" or nil: the
 * registry's type checks (metatables are hidden from recipes). */
int strata_lua_typeof(lua_State *L) {
    if (lua_type(L, 1) == LUA_TUSERDATA)
        for (int i = 0; kind_names[i]; i++)
            if (luaL_testudata(L, 1, kind_mts[i])) { lua_pushstring(L, kind_names[i]); return 1; }
    lua_pushnil(L);
    return 1;
}

/* set_methods(kind, table): the registry's method table of a kind becomes its
 * metatable's __index (for Array, the "methods" field its __index reads). */
int strata_lua_set_methods(lua_State *L) {
    int i = luaL_checkoption(L, 1, NULL, kind_names);
    luaL_checktype(L, 2, LUA_TTABLE);
    luaL_getmetatable(L, kind_mts[i]);
    lua_pushvalue(L, 2);
    lua_setfield(L, -2, strcmp(kind_names[i], "Array") == 0 ? "methods" : "__index");
    return 0;
}

/* abspath(path) -> the canonical absolute path of an existing file, or nil */
int strata_lua_abspath(lua_State *L) {
    const char *p = luaL_checkstring(L, 1);
    char *r = realpath(p, NULL);
    if (!r) { lua_pushnil(L); return 1; }
    lua_pushstring(L, r);
    free(r);
    return 1;
}

int strata_lua_retain(lua_State *L) {
    const strata_geo *g = strata_lua_check_geo(L, 1);
    strata_geo **out = strata_lua_new_geo(L);
    *out = strata_geo_clone(g);
    if (!*out) return strata_lua_error(L, "out of memory");
    strata_lua_geo_ready(L, -1);
    return 1;
}

/* One float per point from an option value at idx: an Array or the name of a
 * point attribute (displace's mask, reduce's weight). An int source is
 * converted into a userdata left on the stack, which keeps it alive. */
const float *strata_lua_point_floats(lua_State *L, int idx, const strata_geo *g, const char *display,
                                     const char *option) {
    if (lua_type(L, idx) == LUA_TSTRING) {
        const char *name = lua_tostring(L, idx);
        const strata_attr *a = strata_geo_find(g, STRATA_POINT, name);
        if (!a) strata_lua_error(L, "%s: %s attribute '%s' not found (a float point attribute, e.g. from distance_to)", display, option, name);
        if (a->components != 1) strata_lua_error(L, "%s: %s attribute '%s' has %d components (needs 1)", display, option, name, a->components);
        if (a->type == STRATA_FLOAT) return a->data->data;
        float *m = lua_newuserdatauv(L, (g->npoints ? g->npoints : 1) * sizeof *m, 0);
        for (size_t i = 0; i < g->npoints; i++) m[i] = (float)((const int32_t *)a->data->data)[i];
        return m;
    }
    larray *a = luaL_testudata(L, idx, STRATA_ARRAY_MT);
    if (!a) strata_lua_error(L, "internal: %s: %s", display, option);
    if (!a->buf) strata_lua_error(L, "%s: option '%s' is a released strata.Array", display, option);
    if (a->comps != 1) strata_lua_error(L, "%s: the %s Array has %d components (needs 1)", display, option, a->comps);
    if (a->n != g->npoints)
        strata_lua_error(L, "%s: the %s has %d values but the geometry has %d points", display, option, (int)a->n, (int)g->npoints);
    if (a->type == STRATA_FLOAT) return a->buf->data;
    float *m = lua_newuserdatauv(L, (a->n ? a->n : 1) * sizeof *m, 0);
    for (size_t i = 0; i < a->n; i++) m[i] = (float)((const int32_t *)a->buf->data)[i];
    return m;
}
