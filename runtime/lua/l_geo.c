/* strata.Mesh, strata.Points and strata.Curve: one C struct (strata_geo), three
 * metatables so error messages and tostring name the right kind. Every method
 * returns a new object; inputs are never changed (copy-on-write clones).
 * The methods are declared, documented and (except the raw accessors) checked
 * in lua/strata/ops_geo.lua; these functions receive the registry's checked
 * arguments and normalised option tables. */
#include "lua/lstrata.h"
#include "geo/noise.h"
#include "geo/crop.h"
#include "io/io.h"
#include <math.h>
#include <stdio.h>
#include <string.h>

static const char *mt_of(strata_geo_kind k) {
    return k == STRATA_MESH ? STRATA_MESH_MT : (k == STRATA_POINTS ? STRATA_POINTS_MT : STRATA_CURVE_MT);
}

strata_geo **strata_lua_new_geo(lua_State *L) {
    lgeo *u = lua_newuserdatauv(L, sizeof *u, 0);
    u->g = NULL;
    luaL_setmetatable(L, STRATA_MESH_MT); /* any geometry metatable: __gc is the same */
    return &u->g;
}

void strata_lua_geo_ready(lua_State *L, int idx) {
    idx = lua_absindex(L, idx);
    lgeo *u = lua_touserdata(L, idx);
    if (u && u->g && u->g->kind != STRATA_MESH) {
        luaL_getmetatable(L, mt_of(u->g->kind)); /* lookups, no allocation */
        lua_setmetatable(L, idx);
    }
}

static lgeo *test_geo(lua_State *L, int idx) {
    lgeo *u = luaL_testudata(L, idx, STRATA_MESH_MT);
    if (!u) u = luaL_testudata(L, idx, STRATA_POINTS_MT);
    if (!u) u = luaL_testudata(L, idx, STRATA_CURVE_MT);
    return u;
}

strata_geo *strata_lua_check_geo(lua_State *L, int idx) {
    lgeo *u = test_geo(L, idx);
    if (!u) {
        const char *msg = lua_pushfstring(L, "strata geometry expected, got %s", luaL_typename(L, idx));
        luaL_argerror(L, idx, msg);
    }
    luaL_argcheck(L, u->g != NULL, idx, "released strata geometry");
    return u->g;
}

strata_geo *strata_lua_check_mesh(lua_State *L, int idx) {
    lgeo *u = luaL_checkudata(L, idx, STRATA_MESH_MT);
    luaL_argcheck(L, u->g != NULL, idx, "released strata.Mesh");
    return u->g;
}

/* ---- the raw accessors check their own arguments, in the registry's wording
 * ("geometry:point: argument 1 (i) must be ..."), without its Lua wrapper ---- */
static const strata_geo *raw_self(lua_State *L, const char *op) {
    lgeo *u = test_geo(L, 1);
    if (!u) {
        strata_lua_error(L, "geometry:%s: expected a strata.Geometry to call it on (g:%s(...)), got %s", op, op,
                         luaL_typename(L, 1));
    }
    if (!u->g) strata_lua_error(L, "geometry:%s: the geometry has been released", op);
    return u->g;
}

static size_t raw_index(lua_State *L, const char *op, size_t count, const char *what) {
    int ok;
    lua_Integer i = lua_tointegerx(L, 2, &ok);
    if (!ok || lua_type(L, 2) != LUA_TNUMBER)
        strata_lua_error(L, "geometry:%s: argument 1 (i) must be a whole number, got %s", op,
                         lua_type(L, 2) == LUA_TNUMBER ? lua_tostring(L, 2) : luaL_typename(L, 2));
    if (i < 1 || (lua_Unsigned)i > count)
        strata_lua_error(L, "geometry:%s: argument 1 (i) must be a whole number from 1 to %I (the %s), got %I", op,
                         (lua_Integer)count, what, i);
    return (size_t)i;
}

static const char *raw_name(lua_State *L, const char *op) {
    if (lua_type(L, 2) != LUA_TSTRING)
        strata_lua_error(L, "geometry:%s: argument 1 (name) must be a string, got %s", op, luaL_typename(L, 2));
    return lua_tostring(L, 2);
}

/* argument 2 of attr/has: 1 and *cls set when given */
static int raw_class(lua_State *L, const char *op, strata_attr_class *cls) {
    if (lua_isnoneornil(L, 3)) return 0;
    const char *s = lua_type(L, 3) == LUA_TSTRING ? lua_tostring(L, 3) : NULL;
    if (!s || strata_attr_class_parse(s, cls))
        strata_lua_error(L, "geometry:%s: argument 2 (class) must be one of point, vertex, face, detail, got %s", op,
                         s ? lua_pushfstring(L, "\"%s\"", s) : luaL_typename(L, 3));
    return 1;
}

static void raw_nargs(lua_State *L, const char *op, int n) {
    if (lua_gettop(L) > n + 1)
        strata_lua_error(L, "geometry:%s: takes %d argument%s; got %d", op, n, n == 1 ? "" : "s", lua_gettop(L) - 1);
}

static int l_gc(lua_State *L) {
    lgeo *u = lua_touserdata(L, 1);
    if (u) { strata_geo_release(u->g); u->g = NULL; }
    return 0;
}

static int l_tostring(lua_State *L) {
    lgeo *u = lua_touserdata(L, 1);
    if (!u->g) { lua_pushliteral(L, "strata geometry (released)"); return 1; }
    const strata_geo *g = u->g;
    if (g->kind == STRATA_MESH) {
        if (strata_geo_all_triangles(g))
            lua_pushfstring(L, "strata.Mesh: %I points, %I triangles", (lua_Integer)g->npoints, (lua_Integer)g->nfaces);
        else
            lua_pushfstring(L, "strata.Mesh: %I points, %I faces", (lua_Integer)g->npoints, (lua_Integer)g->nfaces);
    } else if (g->kind == STRATA_POINTS) lua_pushfstring(L, "strata.Points: %I points", (lua_Integer)g->npoints);
    else lua_pushfstring(L, "strata.Curve: %I points, %s", (lua_Integer)g->npoints, g->closed ? "closed" : "open");
    return 1;
}

/* __len: #g (Lua passes the object twice) */
static int l_len(lua_State *L) { lua_pushinteger(L, (lua_Integer)raw_self(L, "point_count")->npoints); return 1; }

static int l_point_count(lua_State *L) {
    const strata_geo *g = raw_self(L, "point_count");
    raw_nargs(L, "point_count", 0);
    lua_pushinteger(L, (lua_Integer)g->npoints);
    return 1;
}

static int l_face_count(lua_State *L) {
    const strata_geo *g = raw_self(L, "face_count");
    raw_nargs(L, "face_count", 0);
    lua_pushinteger(L, (lua_Integer)g->nfaces);
    return 1;
}

static int l_corner_count(lua_State *L) {
    const strata_geo *g = raw_self(L, "corner_count");
    raw_nargs(L, "corner_count", 0);
    lua_pushinteger(L, (lua_Integer)g->ncorners);
    return 1;
}

static int l_closed(lua_State *L) {
    const strata_geo *g = raw_self(L, "closed");
    raw_nargs(L, "closed", 0);
    lua_pushboolean(L, g->closed);
    return 1;
}

static int l_kind(lua_State *L) {
    static const char *names[] = {"mesh", "points", "curve"};
    const strata_geo *g = raw_self(L, "kind");
    raw_nargs(L, "kind", 0);
    lua_pushstring(L, names[g->kind]);
    return 1;
}

/* attr(name [, class]) -> strata.Array or nil */
static int l_attr(lua_State *L) {
    const strata_geo *g = raw_self(L, "attr");
    const char *name = raw_name(L, "attr");
    strata_attr_class cls;
    int has_cls = raw_class(L, "attr", &cls);
    raw_nargs(L, "attr", 2);
    const strata_attr *a = has_cls ? strata_geo_find(g, cls, name) : strata_geo_find_any(g, name);
    if (!a) { lua_pushnil(L); return 1; }
    larray *r = strata_lua_new_array(L);
    r->buf = strata_buffer_retain(a->data);
    r->n = strata_geo_count(g, a->cls);
    r->comps = a->components;
    r->type = a->type;
    return 1;
}

static int l_has(lua_State *L) {
    const strata_geo *g = raw_self(L, "has");
    const char *name = raw_name(L, "has");
    strata_attr_class cls;
    int has_cls = raw_class(L, "has", &cls);
    raw_nargs(L, "has", 2);
    lua_pushboolean(L, (has_cls ? strata_geo_find(g, cls, name) : strata_geo_find_any(g, name)) != NULL);
    return 1;
}

/* point(i) -> x, y, z */
static int l_point(lua_State *L) {
    const strata_geo *g = raw_self(L, "point");
    size_t i = raw_index(L, "point", g->npoints, "point count");
    raw_nargs(L, "point", 1);
    const float *p = strata_geo_P(g) + 3 * (i - 1);
    lua_pushnumber(L, p[0]); lua_pushnumber(L, p[1]); lua_pushnumber(L, p[2]);
    return 3;
}

/* face(i) -> {p1, p2, p3, ...} 1-based point numbers */
static int l_face(lua_State *L) {
    const strata_geo *g = raw_self(L, "face");
    size_t f = raw_index(L, "face", g->nfaces, "face count");
    raw_nargs(L, "face", 1);
    const uint32_t *fs = strata_geo_face_start(g), *cp = strata_geo_corners(g);
    lua_createtable(L, (int)(fs[f] - fs[f - 1]), 0);
    for (uint32_t k = fs[f - 1]; k < fs[f]; k++) { lua_pushinteger(L, cp[k] + 1); lua_rawseti(L, -2, k - fs[f - 1] + 1); }
    return 1;
}

/* ---- declared methods: arguments and options checked by the registry ---- */

/* The geometry at idx, already type-checked by the registry; a <close>d one
 * still has its type, so check its slot (by name, not Lua's "bad argument"). */
static strata_geo *live(lua_State *L, int idx, const char *op, const char *what) {
    lgeo *u = lua_touserdata(L, idx);
    if (!u || !u->g) strata_lua_error(L, "%s: %s has been released", op, what);
    return u->g;
}

/* A fresh userdata holding a copy-on-write clone of g, pushed (userdata first:
 * if the clone fails, __gc finds an empty slot). The caller modifies *slot. */
static strata_geo *push_clone(lua_State *L, const strata_geo *g, const char *op) {
    strata_geo **out = strata_lua_new_geo(L);
    *out = strata_geo_clone(g);
    if (!*out) strata_lua_error(L, "%s: out of memory", op);
    strata_lua_geo_ready(L, -1);
    return *out;
}

/* set(name, value [, class [, components]]) -> new geometry. Without a class,
 * an array's length picks one: points, then faces, then vertices, then detail (1). */
static int l_set(lua_State *L) {
    const strata_geo *g = live(L, 1, "geometry:set", "the geometry");
    const char *name = lua_tostring(L, 2);
    strata_attr_class cls = STRATA_POINT;
    int explicit_cls = !lua_isnoneornil(L, 4);
    if (explicit_cls && strata_attr_class_parse(lua_tostring(L, 4), &cls))
        return strata_lua_error(L, "internal: geometry:set: class");
    strata_context *ctx = strata_lua_ctx(L);
    if (lua_type(L, 3) == LUA_TNUMBER) {
        int comps = lua_isnoneornil(L, 5) ? 1 : (int)lua_tointeger(L, 5);
        float v = (float)lua_tonumber(L, 3); /* the registry bounds it to 1e30: finite as a float */
        strata_geo *c = push_clone(L, g, "geometry:set");
        float *d = strata_geo_add(ctx, c, cls, name, STRATA_FLOAT, comps);
        if (!d) return strata_lua_raise(L);
        size_t m = strata_geo_count(c, cls) * (size_t)comps;
        for (size_t i = 0; i < m; i++) d[i] = v;
        return 1;
    }
    larray *a = lua_touserdata(L, 3); /* a strata.Array: the registry checked it */
    if (!a || !a->buf) return strata_lua_error(L, "geometry:set: argument 2 (value) has been released");
    if (!lua_isnoneornil(L, 5))
        return strata_lua_error(L, "geometry:set: argument 4 (components) is for a number value; the array has %d component%s",
                                a->comps, a->comps == 1 ? "" : "s");
    if (!explicit_cls) {
        if (a->n == g->npoints) cls = STRATA_POINT;
        else if (a->n == g->nfaces) cls = STRATA_FACE;
        else if (a->n == g->ncorners) cls = STRATA_VERTEX;
        else if (a->n == 1) cls = STRATA_DETAIL;
        else
            return strata_lua_error(L, "geometry:set: '%s': %I elements match no class (%I points, %I faces, %I vertices)",
                                    name, (lua_Integer)a->n, (lua_Integer)g->npoints, (lua_Integer)g->nfaces,
                                    (lua_Integer)g->ncorners);
    }
    if (a->n != strata_geo_count(g, cls))
        return strata_lua_error(L, "geometry:set: '%s': %I elements, but the geometry has %I %s elements", name,
                                (lua_Integer)a->n, (lua_Integer)strata_geo_count(g, cls), strata_attr_class_name(cls));
    const float *fd = a->buf->data;
    if (a->type == STRATA_FLOAT)
        for (size_t i = 0; i < a->n * (size_t)a->comps; i++)
            if (!isfinite(fd[i]))
                return strata_lua_error(L, "geometry:set: '%s': element %I is not finite", name,
                                        (lua_Integer)(i / (size_t)a->comps) + 1);
    strata_geo *c = push_clone(L, g, "geometry:set");
    if (strata_geo_set_buffer(ctx, c, cls, name, a->type, a->comps, a->buf)) return strata_lua_raise(L);
    return 1;
}

/* remove(name [, class]) -> new geometry */
static int l_remove(lua_State *L) {
    const strata_geo *g = live(L, 1, "geometry:remove", "the geometry");
    const char *name = lua_tostring(L, 2);
    strata_attr_class cls;
    if (strcmp(name, "P") == 0) return strata_lua_error(L, "geometry:remove: 'P' cannot be removed");
    int explicit_cls = !lua_isnoneornil(L, 3);
    if (explicit_cls && strata_attr_class_parse(lua_tostring(L, 3), &cls))
        return strata_lua_error(L, "internal: geometry:remove: class");
    strata_geo *c = push_clone(L, g, "geometry:remove");
    if (explicit_cls) strata_geo_remove(c, cls, name);
    else for (int k = 0; k < 4; k++) strata_geo_remove(c, (strata_attr_class)k, name);
    return 1;
}

static int l_attributes(lua_State *L) {
    const strata_geo *g = live(L, 1, "geometry:attributes", "the geometry");
    lua_createtable(L, (int)g->nattrs, 0);
    for (size_t i = 0; i < g->nattrs; i++) {
        const strata_attr *a = &g->attrs[i];
        lua_createtable(L, 0, 4);
        lua_pushstring(L, a->name); lua_setfield(L, -2, "name");
        lua_pushstring(L, strata_attr_class_name(a->cls)); lua_setfield(L, -2, "class");
        lua_pushstring(L, a->type == STRATA_INT ? "int" : "float"); lua_setfield(L, -2, "type");
        lua_pushinteger(L, a->components); lua_setfield(L, -2, "components");
        lua_rawseti(L, -2, (lua_Integer)i + 1);
    }
    return 1;
}

static int l_bounds(lua_State *L) {
    float mn[3], mx[3];
    strata_geo_bounds(live(L, 1, "geometry:bounds", "the geometry"), mn, mx);
    double lo[3] = {mn[0], mn[1], mn[2]}, hi[3] = {mx[0], mx[1], mx[2]};
    strata_lua_push_vec3(L, lo);
    strata_lua_push_vec3(L, hi);
    return 2;
}

static int l_hash(lua_State *L) {
    uint64_t h;
    const strata_geo *g = live(L, 1, "geometry:hash", "the geometry");
    if (strata_geo_hash(strata_lua_ctx(L), g, &h) != STRATA_OK) return strata_lua_raise(L);
    strata_lua_push_hash(L, h);
    return 1;
}

static int l_has_nonfinite(lua_State *L) {
    lua_pushboolean(L, strata_geo_has_nonfinite(live(L, 1, "geometry:has_nonfinite", "the geometry"), 1));
    return 1;
}

static int l_normals(lua_State *L) {
    strata_geo *c = push_clone(L, live(L, 1, "mesh:normals", "the mesh"), "mesh:normals");
    if (strata_geo_compute_normals(strata_lua_ctx(L), c)) return strata_lua_raise(L);
    return 1;
}

static int l_triangulate(lua_State *L) {
    const strata_geo *g = live(L, 1, "mesh:triangulate", "the mesh");
    strata_geo **out = strata_lua_new_geo(L);
    if (strata_geo_triangulate(strata_lua_ctx(L), g, out)) return strata_lua_raise(L);
    return 1;
}

static int l_edges(lua_State *L) {
    strata_edge_report r;
    if (strata_geo_edge_report(strata_lua_ctx(L), live(L, 1, "mesh:edges", "the mesh"), &r)) return strata_lua_raise(L);
    lua_createtable(L, 0, 5);
    lua_pushinteger(L, (lua_Integer)r.edges); lua_setfield(L, -2, "edges");
    lua_pushinteger(L, (lua_Integer)r.open_edges); lua_setfield(L, -2, "open");
    lua_pushinteger(L, (lua_Integer)r.nonmanifold_edges); lua_setfield(L, -2, "nonmanifold");
    lua_pushinteger(L, (lua_Integer)r.misoriented_edges); lua_setfield(L, -2, "misoriented");
    lua_pushboolean(L, r.open_edges == 0 && r.nonmanifold_edges == 0 && r.misoriented_edges == 0);
    lua_setfield(L, -2, "closed");
    return 1;
}

static int l_signed_volume(lua_State *L) {
    lua_pushnumber(L, strata_geo_signed_volume(live(L, 1, "mesh:signed_volume", "the mesh")));
    return 1;
}

/* displace_noise(o): moves points along +Y by amplitude * noise(P) + offset */
static int l_displace_noise(lua_State *L) {
    const strata_geo *g = live(L, 1, "mesh:displace_noise", "the mesh");
    int single = strcmp(strata_lua_get_string(L, 2, "kind"), "perlin") == 0;
    strata_fbm_opts o;
    memset(&o, 0, sizeof o);
    strata_lua_get_vecf(L, 2, "frequency", o.frequency, 3);
    o.octaves = single ? 1 : (int)strata_lua_get_integer(L, 2, "octaves");
    o.lacunarity = (float)strata_lua_get_number(L, 2, "lacunarity");
    o.gain = (float)strata_lua_get_number(L, 2, "gain");
    o.seed = (uint64_t)strata_lua_get_integer(L, 2, "seed");
    double amp = strata_lua_get_number(L, 2, "amplitude"), offset = strata_lua_get_number(L, 2, "offset");
    strata_context *ctx = strata_lua_ctx(L);
    strata_geo *c = push_clone(L, g, "mesh:displace_noise");
    float *P = strata_geo_P_write(c);
    float *h = P ? strata_malloc((c->npoints ? c->npoints : 1) * sizeof *h) : NULL;
    if (!h) return strata_lua_error(L, "mesh:displace_noise: out of memory");
    if (strata_noise_fbm_bulk(ctx, &o, P, c->npoints, h)) { strata_free(h); return strata_lua_raise(L); }
    for (size_t i = 0; i < c->npoints; i++) P[3 * i + 1] += (float)(amp * h[i] + offset);
    strata_free(h);
    if (c->nfaces && strata_geo_compute_normals(ctx, c)) return strata_lua_raise(L);
    return 1;
}

static int l_extrude(lua_State *L) {
    const strata_geo *g = live(L, 1, "mesh:extrude", "the mesh");
    const char *dir = strata_lua_get_string(L, 2, "direction");
    strata_extrude_opts o = {(float)strata_lua_get_number(L, 2, "depth"), dir && !strcmp(dir, "up")};
    strata_geo **out = strata_lua_new_geo(L);
    if (strata_extrude(strata_lua_ctx(L), g, &o, out)) return strata_lua_raise(L);
    return 1;
}

/* crop(o) -> a new mesh with the faces whose centroid is inside [min, max] in XZ */
static int l_crop(lua_State *L) {
    const strata_geo *g = live(L, 1, "mesh:crop", "the mesh");
    float a[2], b[2];
    strata_lua_get_vecf(L, 2, "min", a, 2);
    strata_lua_get_vecf(L, 2, "max", b, 2);
    strata_geo **out = strata_lua_new_geo(L);
    if (strata_mesh_crop_xz(strata_lua_ctx(L), g, a, b, out)) return strata_lua_raise(L);
    return 1;
}

/* ---- saved meshes, for a preview without S.preview ----
 * Only a run that previews remembers them, and it remembers the geometry (a
 * copy-on-write clone in a registry-held list), not the recipe's object: a
 * mesh that was <close>d or collected after its save still previews, and a
 * run without --preview keeps nothing alive. */
#define SAVED_MT "strata.saved_meshes"
static const char SAVED_KEY = 's';

typedef struct saved_list {
    size_t n, cap;
    strata_geo **g;
} saved_list;

static int saved_gc(lua_State *L) {
    saved_list *s = lua_touserdata(L, 1);
    for (size_t i = 0; i < s->n; i++) strata_geo_release(s->g[i]);
    strata_free(s->g);
    s->g = NULL;
    s->n = s->cap = 0;
    return 0;
}

static saved_list *saved(lua_State *L, int create) {
    if (lua_rawgetp(L, LUA_REGISTRYINDEX, &SAVED_KEY) == LUA_TUSERDATA) {
        saved_list *s = lua_touserdata(L, -1);
        lua_pop(L, 1); /* the registry keeps it */
        return s;
    }
    lua_pop(L, 1);
    if (!create) return NULL;
    saved_list *s = lua_newuserdatauv(L, sizeof *s, 0);
    memset(s, 0, sizeof *s);
    luaL_setmetatable(L, SAVED_MT);
    lua_rawsetp(L, LUA_REGISTRYINDEX, &SAVED_KEY);
    return s;
}

static int run_previews(lua_State *L) {
    int on = 0;
    if (lua_getfield(L, LUA_REGISTRYINDEX, "strata.run") == LUA_TTABLE) {
        lua_getfield(L, -1, "preview");
        on = lua_toboolean(L, -1);
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
    return on;
}

static void remember(lua_State *L, const strata_geo *g) {
    saved_list *s = saved(L, 1);
    if (s->n == s->cap) {
        size_t cap = s->cap ? 2 * s->cap : 8;
        strata_geo **p = strata_realloc(s->g, cap * sizeof *p);
        if (!p) strata_lua_error(L, "geometry:save: out of memory (remembering the mesh for --preview)");
        s->g = p;
        s->cap = cap;
    }
    strata_geo *c = strata_geo_clone(g);
    if (!c) strata_lua_error(L, "geometry:save: out of memory (remembering the mesh for --preview)");
    s->g[s->n++] = c;
}

/* save(path, o) -> self */
static int l_save(lua_State *L) {
    const strata_geo *g = live(L, 1, "geometry:save", "the geometry");
    const char *path = lua_tostring(L, 2);
    strata_lua_check_write(L, "geometry:save", path);
    strata_save_opts o = {strata_lua_get_bool(L, 3, "ascii")};
    if (strata_save(strata_lua_ctx(L), g, path, &o)) return strata_lua_raise(L);
    if (g->kind == STRATA_MESH && run_previews(L)) remember(L, g);
    lua_settop(L, 1);
    return 1;
}

/* Pushes a list of fresh meshes holding the geometry saved so far (empty
 * unless the run previews): the caller may close them, the list stays. */
void strata_lua_push_saved(lua_State *L) {
    saved_list *s = saved(L, 0);
    size_t n = s ? s->n : 0;
    lua_createtable(L, (int)n, 0);
    for (size_t i = 0; i < n; i++) {
        strata_geo **out = strata_lua_new_geo(L);
        *out = strata_geo_clone(s->g[i]);
        if (!*out) strata_lua_error(L, "preview: out of memory");
        lua_rawseti(L, -2, (lua_Integer)i + 1);
    }
}

/* _remember(g): g joins the saved meshes a preview without S.preview renders
 * (the stage cache replays a cached stage's saves with it) */
static int l_remember(lua_State *L) {
    const strata_geo *g = strata_lua_check_geo(L, 1);
    if (run_previews(L)) remember(L, g);
    return 0;
}

/* Called with the strata.core table on top: sets up the three metatables and
 * registers the methods (lua/strata/ops_geo.lua declares them). */
void strata_lua_open_geo(lua_State *L) {
    static const luaL_Reg fns[] = {
        {"_remember", l_remember},
        {"Geometry.point_count", l_point_count}, {"Geometry.face_count", l_face_count},
        {"Geometry.corner_count", l_corner_count}, {"Geometry.kind", l_kind}, {"Geometry.closed", l_closed},
        {"Geometry.attr", l_attr}, {"Geometry.has", l_has}, {"Geometry.point", l_point}, {"Geometry.face", l_face},
        {"Geometry.set", l_set}, {"Geometry.remove", l_remove}, {"Geometry.attributes", l_attributes},
        {"Geometry.bounds", l_bounds}, {"Geometry.hash", l_hash}, {"Geometry.has_nonfinite", l_has_nonfinite},
        {"Geometry.save", l_save}, {"Mesh.normals", l_normals}, {"Mesh.triangulate", l_triangulate},
        {"Mesh.edges", l_edges}, {"Mesh.signed_volume", l_signed_volume}, {"Mesh.displace_noise", l_displace_noise},
        {"Mesh.extrude", l_extrude}, {"Mesh.crop", l_crop}, {NULL, NULL}};
    const char *mts[] = {STRATA_MESH_MT, STRATA_POINTS_MT, STRATA_CURVE_MT};
    /* no __index yet: the registry installs each kind's method table
     * (lua/strata/registry.lua, core.set_methods) */
    for (int i = 0; i < 3; i++) {
        luaL_newmetatable(L, mts[i]);
        lua_pushcfunction(L, l_gc); lua_setfield(L, -2, "__gc");
        lua_pushcfunction(L, l_gc); lua_setfield(L, -2, "__close");
        lua_pushcfunction(L, l_tostring); lua_setfield(L, -2, "__tostring");
        lua_pushcfunction(L, l_len); lua_setfield(L, -2, "__len");
        lua_pop(L, 1);
    }
    luaL_newmetatable(L, SAVED_MT);
    lua_pushcfunction(L, saved_gc); lua_setfield(L, -2, "__gc");
    lua_pop(L, 1);
    strata_lua_register(L, fns);
}
