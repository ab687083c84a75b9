/* strata.Array: a whole attribute as one value, combined in bulk without a Lua
 * call per element (arithmetic, pow, clamp, min, max, remap). Elements are
 * 1-based; a vector element reads as a table {x, y, z}. The storage is a
 * copy-on-write strata_buffer, so taking an attribute out of a mesh and
 * putting it into another copies nothing until someone writes. */
#include "lua/lstrata.h"
#include <math.h>
#include <string.h>

larray *strata_lua_new_array(lua_State *L) {
    larray *a = lua_newuserdatauv(L, sizeof *a, 0);
    memset(a, 0, sizeof *a);
    luaL_setmetatable(L, STRATA_ARRAY_MT);
    return a;
}

larray *strata_lua_check_array(lua_State *L, int idx) {
    larray *a = luaL_checkudata(L, idx, STRATA_ARRAY_MT);
    luaL_argcheck(L, a->buf != NULL, idx, "released strata.Array");
    return a;
}

static float get(const larray *a, size_t i) {
    return a->type == STRATA_FLOAT ? ((const float *)a->buf->data)[i] : (float)((const int *)a->buf->data)[i];
}

/* A new float array of n x comps (zeroed). */
static larray *new_float(lua_State *L, size_t n, int comps) {
    size_t bytes;
    if (strata_mul_overflow(n, (size_t)comps * 4, &bytes) || bytes > strata_context_memory_cap(strata_lua_ctx(L)))
        strata_lua_error(L, "array of %d x %d values is larger than the memory cap", (int)n, comps);
    larray *a = strata_lua_new_array(L); /* userdata first: a Lua failure leaks no buffer */
    a->buf = strata_buffer_new(bytes);
    if (!a->buf) strata_lua_error(L, "out of memory for an array of %d bytes", (int)bytes);
    a->n = n;
    a->comps = comps;
    a->type = STRATA_FLOAT;
    return a;
}

/* Operand: an array, a number (broadcast), or a table of comps numbers (per component). */
typedef struct operand { const larray *a; float v[4]; } operand;

static void check_operand(lua_State *L, int idx, size_t n, int comps, operand *o) {
    o->a = NULL;
    if (lua_type(L, idx) == LUA_TNUMBER) {
        float v = (float)lua_tonumber(L, idx);
        for (int k = 0; k < 4; k++) o->v[k] = v;
    } else if (lua_type(L, idx) == LUA_TTABLE) {
        if (luaL_len(L, idx) != comps) strata_lua_error(L, "vector operand needs %d numbers", comps);
        for (int k = 0; k < comps; k++) {
            lua_rawgeti(L, idx, k + 1);
            int ok;
            o->v[k] = (float)lua_tonumberx(L, -1, &ok);
            if (!ok) strata_lua_error(L, "vector operand: component %d is a %s, not a number", k + 1, luaL_typename(L, -1));
            lua_pop(L, 1);
        }
    } else {
        o->a = strata_lua_check_array(L, idx);
        if (o->a->n != n) strata_lua_error(L, "arrays differ in length (%d and %d)", (int)n, (int)o->a->n);
        if (o->a->comps != comps && o->a->comps != 1)
            strata_lua_error(L, "arrays differ in components (%d and %d)", comps, o->a->comps);
    }
}

static float operand_at(const operand *o, size_t i, int k, int comps) {
    if (!o->a) return o->v[k];
    return o->a->comps == 1 ? get(o->a, i) : get(o->a, i * comps + k);
}

typedef float (*binop)(float, float);
static float op_add(float a, float b) { return a + b; }
static float op_sub(float a, float b) { return a - b; }
static float op_mul(float a, float b) { return a * b; }
static float op_div(float a, float b) { return a / b; }
static float op_pow(float a, float b) { return powf(a, b); }
static float op_min(float a, float b) { return a < b ? a : b; }
static float op_max(float a, float b) { return a > b ? a : b; }

static int arith(lua_State *L, binop f) {
    /* either side may be the number; the array decides length and components */
    int ai = luaL_testudata(L, 1, STRATA_ARRAY_MT) ? 1 : 2, bi = 3 - ai;
    const larray *a = strata_lua_check_array(L, ai);
    int comps = a->comps;
    const larray *b = luaL_testudata(L, bi, STRATA_ARRAY_MT);
    if (b && b->comps > comps && a->comps == 1) { /* scalar array * vector array */
        int t = ai; ai = bi; bi = t;
        a = b;
        comps = a->comps;
    }
    /* a scalar array times a vector {x, y, z} gives a vector array */
    if (comps == 1 && lua_type(L, bi) == LUA_TTABLE) {
        lua_Integer len = luaL_len(L, bi);
        if (len >= 1 && len <= 4) comps = (int)len;
    }
    operand o;
    check_operand(L, bi, a->n, comps, &o);
    larray *r = new_float(L, a->n, comps);
    float *d = r->buf->data;
    for (size_t i = 0; i < a->n; i++)
        for (int k = 0; k < comps; k++) {
            float x = a->comps == 1 ? get(a, i) : get(a, i * comps + k), y = operand_at(&o, i, k, comps);
            d[i * comps + k] = ai == 1 ? f(x, y) : f(y, x);
        }
    return 1;
}

static int l_add(lua_State *L) { return arith(L, op_add); }
static int l_sub(lua_State *L) { return arith(L, op_sub); }
static int l_mul(lua_State *L) { return arith(L, op_mul); }
static int l_div(lua_State *L) { return arith(L, op_div); }
static int l_pow(lua_State *L) { return arith(L, op_pow); }
static int l_min(lua_State *L) { return arith(L, op_min); }
static int l_max(lua_State *L) { return arith(L, op_max); }

static int l_unm(lua_State *L) {
    const larray *a = strata_lua_check_array(L, 1);
    size_t m = a->n * (size_t)a->comps;
    larray *r = new_float(L, a->n, a->comps);
    float *d = r->buf->data;
    for (size_t i = 0; i < m; i++) d[i] = -get(a, i);
    return 1;
}

static int l_clamp(lua_State *L) {
    const larray *a = strata_lua_check_array(L, 1);
    float lo = (float)luaL_optnumber(L, 2, 0), hi = (float)luaL_optnumber(L, 3, 1);
    if (lo > hi) strata_lua_error(L, "clamp: low %f is above high %f", (double)lo, (double)hi);
    size_t m = a->n * (size_t)a->comps;
    larray *r = new_float(L, a->n, a->comps);
    float *d = r->buf->data;
    for (size_t i = 0; i < m; i++) {
        float v = get(a, i);
        d[i] = v < lo ? lo : (v > hi ? hi : v);
    }
    return 1;
}

/* remap(in_lo, in_hi [, out_lo = 0, out_hi = 1 [, clamp = true]]): a linear range map
 * (Houdini's fit()). */
static int l_remap(lua_State *L) {
    const larray *a = strata_lua_check_array(L, 1);
    double il = luaL_checknumber(L, 2), ih = luaL_checknumber(L, 3);
    double ol = luaL_optnumber(L, 4, 0), oh = luaL_optnumber(L, 5, 1);
    int clamp = lua_isnoneornil(L, 6) ? 1 : lua_toboolean(L, 6);
    if (il == ih) strata_lua_error(L, "remap: the input range is empty (%f to %f)", il, ih);
    size_t m = a->n * (size_t)a->comps;
    larray *r = new_float(L, a->n, a->comps);
    float *d = r->buf->data;
    for (size_t i = 0; i < m; i++) {
        double t = (get(a, i) - il) / (ih - il);
        if (clamp) t = t < 0 ? 0 : (t > 1 ? 1 : t);
        d[i] = (float)(ol + t * (oh - ol));
    }
    return 1;
}

/* _ramp_apply(a, xs, ys, components, mode) -> Array: a range map. xs: the
 * keys' positions, increasing; ys: components values per key, flat; mode 0
 * constant (the value of the last key at or below x), 1 linear, 2 smooth
 * (smoothstep between neighbouring keys). Outside the keys: the end values.
 * Validated in lua/strata/ops_color.lua. */
static int l_ramp_apply(lua_State *L) {
    const larray *a = strata_lua_check_array(L, 1);
    luaL_checktype(L, 2, LUA_TTABLE);
    luaL_checktype(L, 3, LUA_TTABLE);
    int comps = (int)luaL_checkinteger(L, 4), mode = (int)luaL_checkinteger(L, 5);
    size_t nk = lua_rawlen(L, 2);
    if (a->comps != 1) strata_lua_error(L, "ramp: needs a scalar array (one component), got %d components", a->comps);
    if (nk < 1 || nk > 4096 || comps < 1 || comps > 4 || lua_rawlen(L, 3) != nk * (size_t)comps)
        strata_lua_error(L, "internal: ramp keys");
    double xs[4096], *ys = lua_newuserdatauv(L, nk * (size_t)comps * sizeof *ys, 0);
    for (size_t k = 0; k < nk; k++) {
        lua_rawgeti(L, 2, (lua_Integer)k + 1);
        xs[k] = lua_tonumber(L, -1);
        lua_pop(L, 1);
    }
    for (size_t k = 0; k < nk * (size_t)comps; k++) {
        lua_rawgeti(L, 3, (lua_Integer)k + 1);
        ys[k] = lua_tonumber(L, -1);
        lua_pop(L, 1);
    }
    larray *r = new_float(L, a->n, comps);
    float *d = r->buf->data;
    for (size_t i = 0; i < a->n; i++) {
        double x = get(a, i);
        size_t lo = 0, hi = nk; /* the first key above x */
        while (lo < hi) {
            size_t mid = (lo + hi) / 2;
            if (xs[mid] <= x) lo = mid + 1; else hi = mid;
        }
        const double *y0, *y1;
        double t = 0;
        if (lo == 0) y0 = y1 = ys;                                     /* below the first key */
        else if (lo == nk) y0 = y1 = ys + (nk - 1) * (size_t)comps;    /* at or above the last */
        else {
            y0 = ys + (lo - 1) * (size_t)comps;
            y1 = ys + lo * (size_t)comps;
            t = (x - xs[lo - 1]) / (xs[lo] - xs[lo - 1]);
            if (mode == 0) t = 0;
            else if (mode == 2) t = t * t * (3 - 2 * t);
        }
        for (int c = 0; c < comps; c++) d[i * (size_t)comps + (size_t)c] = (float)(y0[c] + t * (y1[c] - y0[c]));
    }
    return 1;
}

static int l_abs(lua_State *L) {
    const larray *a = strata_lua_check_array(L, 1);
    size_t m = a->n * (size_t)a->comps;
    larray *r = new_float(L, a->n, a->comps);
    float *d = r->buf->data;
    for (size_t i = 0; i < m; i++) d[i] = fabsf(get(a, i));
    return 1;
}

/* component(k): the k-th component (1-based) as a scalar array */
static int l_component(lua_State *L) {
    const larray *a = strata_lua_check_array(L, 1);
    lua_Integer k = luaL_checkinteger(L, 2);
    if (k < 1 || k > a->comps) strata_lua_error(L, "component %d of a %d-component array", (int)k, a->comps);
    larray *r = new_float(L, a->n, 1);
    float *d = r->buf->data;
    for (size_t i = 0; i < a->n; i++) d[i] = get(a, i * a->comps + (size_t)(k - 1));
    return 1;
}

static int l_length(lua_State *L) {
    const larray *a = strata_lua_check_array(L, 1);
    larray *r = new_float(L, a->n, 1);
    float *d = r->buf->data;
    for (size_t i = 0; i < a->n; i++) {
        double s = 0;
        for (int k = 0; k < a->comps; k++) { double v = get(a, i * a->comps + k); s += v * v; }
        d[i] = (float)sqrt(s);
    }
    return 1;
}

/* Fixed-order sums, so reductions do not depend on anything but the data. */
static int l_sum(lua_State *L) {
    const larray *a = strata_lua_check_array(L, 1);
    for (int k = 0; k < a->comps; k++) {
        double s = 0;
        for (size_t i = 0; i < a->n; i++) s += get(a, i * a->comps + k);
        lua_pushnumber(L, s);
    }
    return a->comps;
}

static int l_range(lua_State *L) {
    const larray *a = strata_lua_check_array(L, 1);
    size_t m = a->n * (size_t)a->comps;
    if (!m) return 0;
    double lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; i < m; i++) { double v = get(a, i); if (v < lo) lo = v; if (v > hi) hi = v; }
    lua_pushnumber(L, lo);
    lua_pushnumber(L, hi);
    return 2;
}

/* map(fn): fn(i, x [, y, z, w]) -> new value(s); one Lua call per element (slow path). */
static int l_map(lua_State *L) {
    const larray *a = strata_lua_check_array(L, 1);
    luaL_checktype(L, 2, LUA_TFUNCTION);
    larray *r = new_float(L, a->n, a->comps);
    float *d = r->buf->data;
    for (size_t i = 0; i < a->n; i++) {
        lua_pushvalue(L, 2);
        lua_pushinteger(L, (lua_Integer)i + 1);
        for (int k = 0; k < a->comps; k++) lua_pushnumber(L, get(a, i * a->comps + k));
        lua_call(L, 1 + a->comps, a->comps);
        for (int k = 0; k < a->comps; k++) {
            int ok;
            d[i * a->comps + k] = (float)lua_tonumberx(L, -a->comps + k, &ok);
            if (!ok) strata_lua_error(L, "map: the function must return %d number%s (element %d)", a->comps,
                                     a->comps == 1 ? "" : "s", (int)i + 1);
        }
        lua_pop(L, a->comps);
    }
    return 1;
}

static int l_totable(lua_State *L) {
    const larray *a = strata_lua_check_array(L, 1);
    size_t m = a->n * (size_t)a->comps;
    lua_createtable(L, (int)m, 0);
    for (size_t i = 0; i < m; i++) {
        if (a->type == STRATA_INT) lua_pushinteger(L, ((const int *)a->buf->data)[i]);
        else lua_pushnumber(L, ((const float *)a->buf->data)[i]);
        lua_rawseti(L, -2, (lua_Integer)i + 1);
    }
    return 1;
}

static int l_components(lua_State *L) { lua_pushinteger(L, strata_lua_check_array(L, 1)->comps); return 1; }
static int l_type(lua_State *L) { lua_pushstring(L, strata_lua_check_array(L, 1)->type == STRATA_INT ? "int" : "float"); return 1; }
static int l_len(lua_State *L) { lua_pushinteger(L, (lua_Integer)strata_lua_check_array(L, 1)->n); return 1; }

static size_t check_index(lua_State *L, const larray *a, int idx) {
    lua_Integer i = luaL_checkinteger(L, idx);
    if (i < 1 || (size_t)i > a->n) strata_lua_error(L, "index %d out of range 1..%d", (int)i, (int)a->n);
    return (size_t)(i - 1);
}

static int l_index(lua_State *L) {
    const larray *a = strata_lua_check_array(L, 1);
    if (lua_type(L, 2) != LUA_TNUMBER) {
        /* the registry's method table: a missing name raises, naming the nearest */
        if (luaL_getmetafield(L, 1, "methods") == LUA_TNIL) return 0;
        lua_pushvalue(L, 2);
        lua_gettable(L, -2);
        return 1;
    }
    size_t i = check_index(L, a, 2);
    if (a->comps == 1) {
        if (a->type == STRATA_INT) lua_pushinteger(L, ((const int *)a->buf->data)[i]);
        else lua_pushnumber(L, get(a, i));
        return 1;
    }
    lua_createtable(L, a->comps, 0);
    for (int k = 0; k < a->comps; k++) {
        lua_pushnumber(L, get(a, i * a->comps + k));
        lua_rawseti(L, -2, k + 1);
    }
    return 1;
}

static int l_newindex(lua_State *L) {
    larray *a = strata_lua_check_array(L, 1);
    size_t i = check_index(L, a, 2);
    float v[4];
    if (a->comps == 1 || lua_type(L, 3) == LUA_TNUMBER) { /* a number fills every component */
        v[0] = (float)luaL_checknumber(L, 3);
        for (int k = 1; k < a->comps; k++) v[k] = v[0];
    } else {
        if (!lua_istable(L, 3)) strata_lua_error(L, "array element %d: expected a number or a table of %d numbers, got %s",
                                                 (int)i + 1, a->comps, luaL_typename(L, 3));
        for (int k = 0; k < a->comps; k++) {
            lua_rawgeti(L, 3, k + 1);
            int ok;
            v[k] = (float)lua_tonumberx(L, -1, &ok);
            if (!ok) strata_lua_error(L, "array element %d: component %d is not a number", (int)i + 1, k + 1);
            lua_pop(L, 1);
        }
    }
    if (strata_buffer_make_unique(&a->buf)) strata_lua_error(L, "out of memory");
    for (int k = 0; k < a->comps; k++) {
        if (a->type == STRATA_INT) ((int *)a->buf->data)[i * a->comps + k] = (int)v[k];
        else ((float *)a->buf->data)[i * a->comps + k] = v[k];
    }
    return 0;
}

static int l_gc(lua_State *L) {
    larray *a = luaL_checkudata(L, 1, STRATA_ARRAY_MT);
    strata_buffer_release(a->buf);
    a->buf = NULL;
    return 0;
}

static int l_tostring(lua_State *L) {
    larray *a = luaL_checkudata(L, 1, STRATA_ARRAY_MT);
    if (!a->buf) lua_pushliteral(L, "strata.Array (released)");
    else lua_pushfstring(L, "strata.Array: %d x %s%d", (int)a->n, a->type == STRATA_INT ? "int" : "float", a->comps);
    return 1;
}

/* S.array(n, comps [, fill]) or S.array{...} (flat list of numbers, comps = 1) */
static int l_new(lua_State *L) {
    if (lua_istable(L, 1)) {
        lua_Integer n = luaL_len(L, 1);
        int comps = (int)luaL_optinteger(L, 2, 1);
        if (comps < 1 || comps > 4 || n % comps) strata_lua_error(L, "array: %d numbers do not make %d-component elements", (int)n, comps);
        larray *r = new_float(L, (size_t)(n / comps), comps);
        float *d = r->buf->data;
        for (lua_Integer i = 0; i < n; i++) {
            lua_rawgeti(L, 1, i + 1);
            int ok;
            d[i] = (float)lua_tonumberx(L, -1, &ok);
            if (!ok) strata_lua_error(L, "array: element %d is not a number", (int)i + 1);
            lua_pop(L, 1);
        }
        return 1;
    }
    lua_Integer n = luaL_checkinteger(L, 1);
    int comps = (int)luaL_optinteger(L, 2, 1);
    if (n < 0 || n > ((lua_Integer)1 << 32)) strata_lua_error(L, "array: bad length %d", (int)n);
    if (comps < 1 || comps > 4) strata_lua_error(L, "array: components must be 1 to 4");
    float fill = (float)luaL_optnumber(L, 3, 0);
    larray *r = new_float(L, (size_t)n, comps);
    float *d = r->buf->data;
    for (size_t i = 0; i < (size_t)n * comps; i++) d[i] = fill;
    return 1;
}

void strata_lua_open_array(lua_State *L) {
    static const luaL_Reg meta[] = {
        {"__add", l_add}, {"__sub", l_sub}, {"__mul", l_mul}, {"__div", l_div}, {"__pow", l_pow},
        {"__unm", l_unm}, {"__len", l_len}, {"__index", l_index}, {"__newindex", l_newindex},
        {"__gc", l_gc}, {"__close", l_gc}, {"__tostring", l_tostring}, {NULL, NULL}};
    /* declared in lua/strata/ops_array.lua, which installs them as the
     * metatable's "methods" (l_index reads it) */
    static const luaL_Reg methods[] = {
        {"Array.pow", l_pow}, {"Array.clamp", l_clamp}, {"Array.min", l_min}, {"Array.max", l_max},
        {"_ramp_apply", l_ramp_apply}, {"Array.remap", l_remap}, {"Array.abs", l_abs}, {"Array.component", l_component}, {"Array.length", l_length},
        {"Array.sum", l_sum}, {"Array.range", l_range}, {"Array.map", l_map}, {"Array.totable", l_totable},
        {"Array.components", l_components}, {"Array.type", l_type}, {"Array.add", l_add}, {"Array.sub", l_sub},
        {"Array.mul", l_mul}, {"Array.div", l_div}, {NULL, NULL}};
    luaL_newmetatable(L, STRATA_ARRAY_MT);
    luaL_setfuncs(L, meta, 0);
    lua_pop(L, 1);
    strata_lua_register(L, methods);
    (void)l_new;
}

int strata_lua_array_new(lua_State *L) { return l_new(L); }
