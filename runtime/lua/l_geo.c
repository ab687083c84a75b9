/* strata.Mesh, strata.Points and strata.Curve: one C struct (strata_geo), three
 * metatables so error messages and tostring name the right kind. Every method
 * returns a new object; inputs are never changed (copy-on-write clones). */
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

void strata_lua_push_geo(lua_State *L, strata_geo *g) {
    /* created empty first (liolib's newprefile): a failure below still leaves a
     * consistent object for __gc */
    lgeo *u = lua_newuserdatauv(L, sizeof *u, 0);
    u->g = NULL;
    luaL_setmetatable(L, mt_of(g->kind));
    u->g = g;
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

strata_geo *strata_lua_check_geo(lua_State *L, int idx) {
    lgeo *u = luaL_testudata(L, idx, STRATA_MESH_MT);
    if (!u) u = luaL_testudata(L, idx, STRATA_POINTS_MT);
    if (!u) u = luaL_testudata(L, idx, STRATA_CURVE_MT);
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

static strata_geo *clone_or_die(lua_State *L, const strata_geo *g) {
    strata_geo *c = strata_geo_clone(g);
    if (!c) strata_lua_error(L, "out of memory");
    return c;
}

/* Runs a fallible call on a fresh clone; on failure releases the clone and raises. */
#define CHECKED(L, clone, call) do { if ((call) != STRATA_OK) { strata_geo_release(clone); return strata_lua_raise(L); } } while (0)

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

static int l_point_count(lua_State *L) { lua_pushinteger(L, (lua_Integer)strata_lua_check_geo(L, 1)->npoints); return 1; }
static int l_face_count(lua_State *L) { lua_pushinteger(L, (lua_Integer)strata_lua_check_geo(L, 1)->nfaces); return 1; }
static int l_corner_count(lua_State *L) { lua_pushinteger(L, (lua_Integer)strata_lua_check_geo(L, 1)->ncorners); return 1; }
static int l_closed(lua_State *L) { lua_pushboolean(L, strata_lua_check_geo(L, 1)->closed); return 1; }

static int l_kind(lua_State *L) {
    static const char *names[] = {"mesh", "points", "curve"};
    lua_pushstring(L, names[strata_lua_check_geo(L, 1)->kind]);
    return 1;
}

static int parse_class(lua_State *L, int idx, strata_attr_class *cls) {
    if (lua_isnoneornil(L, idx)) return 0;
    const char *s = luaL_checkstring(L, idx);
    if (strata_attr_class_parse(s, cls))
        strata_lua_error(L, "unknown attribute class '%s' (point, vertex, face or detail)", s);
    return 1;
}

/* attr(name [, class]) -> strata.Array or nil */
static int l_attr(lua_State *L) {
    const strata_geo *g = strata_lua_check_geo(L, 1);
    const char *name = luaL_checkstring(L, 2);
    strata_attr_class cls;
    const strata_attr *a = parse_class(L, 3, &cls) ? strata_geo_find(g, cls, name) : strata_geo_find_any(g, name);
    if (!a) { lua_pushnil(L); return 1; }
    strata_lua_push_array(L, strata_buffer_retain(a->data), strata_geo_count(g, a->cls), a->components, a->type);
    return 1;
}

static int l_has(lua_State *L) {
    const strata_geo *g = strata_lua_check_geo(L, 1);
    const char *name = luaL_checkstring(L, 2);
    strata_attr_class cls;
    lua_pushboolean(L, (parse_class(L, 3, &cls) ? strata_geo_find(g, cls, name) : strata_geo_find_any(g, name)) != NULL);
    return 1;
}

/* set(name, array_or_number [, class [, components]]) -> new geometry.
 * Without a class, the array's length picks one: points, then faces, then
 * vertices, then detail (1). */
static int l_set(lua_State *L) {
    strata_geo *g = strata_lua_check_geo(L, 1);
    const char *name = luaL_checkstring(L, 2);
    strata_attr_class cls = STRATA_POINT;
    int explicit_cls = parse_class(L, 4, &cls);
    strata_context *ctx = strata_lua_ctx(L);
    if (lua_type(L, 3) == LUA_TNUMBER) {
        if (!explicit_cls) cls = STRATA_POINT;
        int comps = (int)luaL_optinteger(L, 5, 1);
        if (comps < 1 || comps > 4) strata_lua_error(L, "set: components must be 1 to 4");
        strata_geo *c = clone_or_die(L, g);
        float *d = strata_geo_add(ctx, c, cls, name, STRATA_FLOAT, comps);
        if (!d) { strata_geo_release(c); return strata_lua_raise(L); }
        float v = (float)lua_tonumber(L, 3);
        if (!isfinite(v)) { strata_geo_release(c); strata_lua_error(L, "set '%s': the value is not finite", name); }
        size_t m = strata_geo_count(c, cls) * (size_t)comps;
        for (size_t i = 0; i < m; i++) d[i] = v;
        strata_lua_push_geo(L, c);
        return 1;
    }
    larray *a = strata_lua_check_array(L, 3);
    if (!explicit_cls) {
        if (a->n == g->npoints) cls = STRATA_POINT;
        else if (a->n == g->nfaces) cls = STRATA_FACE;
        else if (a->n == g->ncorners) cls = STRATA_VERTEX;
        else if (a->n == 1) cls = STRATA_DETAIL;
        else strata_lua_error(L, "set '%s': %d elements match no class (%d points, %d faces, %d vertices)", name,
                              (int)a->n, (int)g->npoints, (int)g->nfaces, (int)g->ncorners);
    }
    if (a->n != strata_geo_count(g, cls))
        strata_lua_error(L, "set '%s': %d elements, but the geometry has %d %s elements", name, (int)a->n,
                         (int)strata_geo_count(g, cls), strata_attr_class_name(cls));
    const float *fd = a->buf->data;
    if (a->type == STRATA_FLOAT)
        for (size_t i = 0; i < a->n * (size_t)a->comps; i++)
            if (!isfinite(fd[i])) strata_lua_error(L, "set '%s': element %d is not finite", name, (int)(i / a->comps) + 1);
    strata_geo *c = clone_or_die(L, g);
    CHECKED(L, c, strata_geo_set_buffer(ctx, c, cls, name, a->type, a->comps, a->buf));
    strata_lua_push_geo(L, c);
    return 1;
}

static int l_remove(lua_State *L) {
    strata_geo *g = strata_lua_check_geo(L, 1);
    const char *name = luaL_checkstring(L, 2);
    strata_attr_class cls;
    if (strcmp(name, "P") == 0) strata_lua_error(L, "remove: 'P' cannot be removed");
    strata_geo *c = clone_or_die(L, g);
    if (parse_class(L, 3, &cls)) strata_geo_remove(c, cls, name);
    else for (int k = 0; k < 4; k++) strata_geo_remove(c, (strata_attr_class)k, name);
    strata_lua_push_geo(L, c);
    return 1;
}

static int l_attributes(lua_State *L) {
    const strata_geo *g = strata_lua_check_geo(L, 1);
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
    strata_geo_bounds(strata_lua_check_geo(L, 1), mn, mx);
    double lo[3] = {mn[0], mn[1], mn[2]}, hi[3] = {mx[0], mx[1], mx[2]};
    strata_lua_push_vec3(L, lo);
    strata_lua_push_vec3(L, hi);
    return 2;
}

static int l_hash(lua_State *L) {
    strata_lua_push_hash(L, strata_geo_hash(strata_lua_check_geo(L, 1)));
    return 1;
}

/* point(i) -> x, y, z */
static int l_point(lua_State *L) {
    const strata_geo *g = strata_lua_check_geo(L, 1);
    lua_Integer i = luaL_checkinteger(L, 2);
    if (i < 1 || (size_t)i > g->npoints) strata_lua_error(L, "point %d out of range 1..%d", (int)i, (int)g->npoints);
    const float *p = strata_geo_P(g) + 3 * (i - 1);
    lua_pushnumber(L, p[0]); lua_pushnumber(L, p[1]); lua_pushnumber(L, p[2]);
    return 3;
}

/* face(i) -> {p1, p2, p3, ...} 1-based point numbers */
static int l_face(lua_State *L) {
    const strata_geo *g = strata_lua_check_geo(L, 1);
    lua_Integer f = luaL_checkinteger(L, 2);
    if (f < 1 || (size_t)f > g->nfaces) strata_lua_error(L, "face %d out of range 1..%d", (int)f, (int)g->nfaces);
    const uint32_t *fs = strata_geo_face_start(g), *cp = strata_geo_corners(g);
    lua_createtable(L, (int)(fs[f] - fs[f - 1]), 0);
    for (uint32_t k = fs[f - 1]; k < fs[f]; k++) { lua_pushinteger(L, cp[k] + 1); lua_rawseti(L, -2, k - fs[f - 1] + 1); }
    return 1;
}

static int l_normals(lua_State *L) {
    strata_geo *c = clone_or_die(L, strata_lua_check_mesh(L, 1));
    CHECKED(L, c, strata_geo_compute_normals(strata_lua_ctx(L), c));
    strata_lua_push_geo(L, c);
    return 1;
}

static int l_triangulate(lua_State *L) {
    strata_geo *r = NULL;
    if (strata_geo_triangulate(strata_lua_ctx(L), strata_lua_check_mesh(L, 1), &r)) return strata_lua_raise(L);
    strata_lua_push_geo(L, r);
    return 1;
}

static int l_edges(lua_State *L) {
    strata_edge_report r;
    if (strata_geo_edge_report(strata_lua_ctx(L), strata_lua_check_mesh(L, 1), &r)) return strata_lua_raise(L);
    lua_createtable(L, 0, 5);
    lua_pushinteger(L, (lua_Integer)r.edges); lua_setfield(L, -2, "edges");
    lua_pushinteger(L, (lua_Integer)r.open_edges); lua_setfield(L, -2, "open");
    lua_pushinteger(L, (lua_Integer)r.nonmanifold_edges); lua_setfield(L, -2, "nonmanifold");
    lua_pushinteger(L, (lua_Integer)r.misoriented_edges); lua_setfield(L, -2, "misoriented");
    lua_pushboolean(L, r.open_edges == 0 && r.nonmanifold_edges == 0 && r.misoriented_edges == 0);
    lua_setfield(L, -2, "closed");
    return 1;
}

static int l_signed_volume(lua_State *L) { lua_pushnumber(L, strata_geo_signed_volume(strata_lua_check_mesh(L, 1))); return 1; }

static int l_has_nonfinite(lua_State *L) {
    lua_pushboolean(L, strata_geo_has_nonfinite(strata_lua_check_geo(L, 1), 1));
    return 1;
}

/* displace_noise{kind = "fbm", amplitude, frequency, octaves, lacunarity, gain, seed, offset}:
 * moves points along +Y by amplitude * fbm(P) + offset (a terrain height field). */
static int l_displace_noise(lua_State *L) {
    strata_geo *g = strata_lua_check_geo(L, 1);
    luaL_checktype(L, 2, LUA_TTABLE);
    strata_lua_check_keys(L, 2, "displace_noise",
                          STRATA_KEYS("kind", "amplitude", "frequency", "octaves", "lacunarity", "gain", "seed", "offset"), 0);
    lua_getfield(L, 2, "kind");
    if (!lua_isnil(L, -1) && lua_type(L, -1) != LUA_TSTRING)
        strata_lua_error(L, "displace_noise: option 'kind' must be a string, got %s", luaL_typename(L, -1));
    const char *kind = lua_isnil(L, -1) ? "fbm" : lua_tostring(L, -1);
    if (strcmp(kind, "fbm") != 0 && strcmp(kind, "perlin") != 0)
        strata_lua_error(L, "displace_noise: unknown kind '%s' (fbm, perlin)", kind);
    int single = strcmp(kind, "perlin") == 0;
    lua_pop(L, 1);
    strata_fbm_opts o = {0};
    double freq[3] = {0.01, 0.01, 0.01};
    strata_lua_opt_vec(L, 2, "frequency", freq, 3);
    for (int k = 0; k < 3; k++) o.frequency[k] = (float)freq[k];
    o.octaves = single ? 1 : strata_lua_opt_integer(L, 2, "octaves", 5);
    o.lacunarity = (float)strata_lua_opt_number(L, 2, "lacunarity", 2);
    o.gain = (float)strata_lua_opt_number(L, 2, "gain", 0.5);
    double amp = strata_lua_opt_number(L, 2, "amplitude", 1), offset = strata_lua_opt_number(L, 2, "offset", 0);
    lua_getfield(L, 2, "seed");
    if (!lua_isnil(L, -1)) {
        int ok;
        o.seed = (uint64_t)lua_tointegerx(L, -1, &ok);
        if (!ok) strata_lua_error(L, "displace_noise: option 'seed' must be a whole number, got %s", luaL_tolstring(L, -1, NULL));
    }
    lua_pop(L, 1);
    if (o.octaves < 1 || o.octaves > 16) strata_lua_error(L, "displace_noise: octaves must be 1 to 16 (got %d)", o.octaves);
    /* checked after the cast to float: 1e39 is finite as a double, not as a float */
    if (!isfinite(amp) || !isfinite(offset) || !(o.lacunarity > 0) || !(o.gain > 0) || !isfinite(o.lacunarity) ||
        !isfinite(o.gain) || !isfinite((float)amp) || !isfinite((float)offset))
        strata_lua_error(L, "displace_noise: amplitude, offset, lacunarity and gain must be finite (and the last two > 0)");
    for (int k = 0; k < 3; k++)
        if (!isfinite(freq[k]) || freq[k] < 0) strata_lua_error(L, "displace_noise: frequency must be finite and >= 0");
    strata_context *ctx = strata_lua_ctx(L);
    strata_geo *c = clone_or_die(L, g);
    float *h = strata_malloc((c->npoints ? c->npoints : 1) * sizeof *h);
    float *P = strata_geo_P_write(c);
    if (!h || !P) { strata_free(h); strata_geo_release(c); return strata_lua_error(L, "out of memory"); }
    if (strata_noise_fbm_bulk(ctx, &o, P, c->npoints, h)) { strata_free(h); strata_geo_release(c); return strata_lua_raise(L); }
    for (size_t i = 0; i < c->npoints; i++) P[3 * i + 1] += (float)(amp * h[i] + offset);
    strata_free(h);
    if (c->nfaces) CHECKED(L, c, strata_geo_compute_normals(ctx, c));
    strata_lua_push_geo(L, c);
    return 1;
}

static int l_extrude(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    strata_lua_check_keys(L, 2, "extrude", STRATA_KEYS("depth"), 0);
    strata_extrude_opts o = {(float)strata_lua_opt_number(L, 2, "depth", 10)};
    strata_geo *r = NULL;
    if (strata_extrude(strata_lua_ctx(L), g, &o, &r)) return strata_lua_raise(L);
    strata_lua_push_geo(L, r);
    return 1;
}

/* crop{min = {x, z}, max = {x, z}} -> a new mesh with the faces whose centroid is inside */
static int l_crop(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    strata_lua_check_keys(L, 2, "crop", STRATA_KEYS("min", "max"), 0);
    double mn[2], mx[2];
    if (strata_lua_opt_vec(L, 2, "min", mn, 2) != 2 || strata_lua_opt_vec(L, 2, "max", mx, 2) != 2)
        strata_lua_error(L, "crop: 'min' and 'max' ({x, z} each) are required");
    float a[2] = {(float)mn[0], (float)mn[1]}, b[2] = {(float)mx[0], (float)mx[1]};
    strata_geo *r = NULL;
    if (strata_mesh_crop_xz(strata_lua_ctx(L), g, a, b, &r)) return strata_lua_raise(L);
    strata_lua_push_geo(L, r);
    return 1;
}

static const char SAVED_KEY = 's';

/* save(path [, {ascii = bool}]) -> self. Remembers saved meshes for the preview. */
static int l_save(lua_State *L) {
    strata_geo *g = strata_lua_check_geo(L, 1);
    const char *path = luaL_checkstring(L, 2);
    strata_lua_check_keys(L, 3, "save", STRATA_KEYS("ascii"), 0);
    strata_lua_check_write(L, "save", path);
    strata_save_opts o = {strata_lua_opt_bool(L, 3, "ascii", 0)};
    if (strata_save(strata_lua_ctx(L), g, path, &o)) return strata_lua_raise(L);
    if (g->kind == STRATA_MESH) {
        if (lua_rawgetp(L, LUA_REGISTRYINDEX, &SAVED_KEY) != LUA_TTABLE) {
            lua_pop(L, 1);
            lua_newtable(L);
            lua_pushvalue(L, -1);
            lua_rawsetp(L, LUA_REGISTRYINDEX, &SAVED_KEY);
        }
        lua_pushvalue(L, 1);
        lua_rawseti(L, -2, (lua_Integer)luaL_len(L, -2) + 1);
        lua_pop(L, 1);
    }
    lua_settop(L, 1);
    return 1;
}

/* Pushes the list of meshes saved so far (a table, maybe empty). */
void strata_lua_push_saved(lua_State *L) {
    if (lua_rawgetp(L, LUA_REGISTRYINDEX, &SAVED_KEY) != LUA_TTABLE) { lua_pop(L, 1); lua_newtable(L); }
}

void strata_lua_open_geo(lua_State *L) {
    static const luaL_Reg methods[] = {
        {"point_count", l_point_count}, {"face_count", l_face_count}, {"corner_count", l_corner_count},
        {"kind", l_kind}, {"closed", l_closed}, {"attr", l_attr}, {"has", l_has}, {"set", l_set},
        {"remove", l_remove}, {"attributes", l_attributes}, {"bounds", l_bounds}, {"hash", l_hash},
        {"point", l_point}, {"face", l_face}, {"normals", l_normals}, {"triangulate", l_triangulate},
        {"edges", l_edges}, {"signed_volume", l_signed_volume}, {"has_nonfinite", l_has_nonfinite},
        {"displace_noise", l_displace_noise}, {"extrude", l_extrude}, {"crop", l_crop}, {"save", l_save}, {NULL, NULL}};
    const char *mts[] = {STRATA_MESH_MT, STRATA_POINTS_MT, STRATA_CURVE_MT};
    luaL_newlib(L, methods);
    for (int i = 0; i < 3; i++) {
        luaL_newmetatable(L, mts[i]);
        lua_pushvalue(L, -2);
        lua_setfield(L, -2, "__index");
        lua_pushcfunction(L, l_gc); lua_setfield(L, -2, "__gc");
        lua_pushcfunction(L, l_gc); lua_setfield(L, -2, "__close");
        lua_pushcfunction(L, l_tostring); lua_setfield(L, -2, "__tostring");
        lua_pushcfunction(L, l_point_count); lua_setfield(L, -2, "__len");
        lua_pop(L, 1);
    }
    /* the shared methods table, so lua/strata can add methods written in Lua */
    lua_setfield(L, LUA_REGISTRYINDEX, "strata.geo_methods");
}
