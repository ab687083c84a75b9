/* strata.Volume: an OpenVDB level set behind the C bridge. */
#include "lua/lstrata.h"
#include <math.h>
#include <stdio.h>
#include <string.h>

strata_volume **strata_lua_new_volume(lua_State *L) {
    lvolume *u = lua_newuserdatauv(L, sizeof *u, 0);
    u->v = NULL;
    luaL_setmetatable(L, STRATA_VOLUME_MT);
    return &u->v;
}

void strata_lua_push_volume(lua_State *L, strata_volume *v) {
    lvolume *u = lua_newuserdatauv(L, sizeof *u, 0);
    u->v = NULL;
    luaL_setmetatable(L, STRATA_VOLUME_MT);
    u->v = v;
}

static strata_volume *check(lua_State *L, int idx) {
    lvolume *u = luaL_checkudata(L, idx, STRATA_VOLUME_MT);
    luaL_argcheck(L, u->v != NULL, idx, "released strata.Volume");
    return u->v;
}

static int l_gc(lua_State *L) {
    lvolume *u = luaL_checkudata(L, 1, STRATA_VOLUME_MT);
    strata_volume_release(u->v);
    u->v = NULL;
    return 0;
}

static int l_tostring(lua_State *L) {
    lvolume *u = luaL_checkudata(L, 1, STRATA_VOLUME_MT);
    if (!u->v) lua_pushliteral(L, "strata.Volume (released)");
    else {
        char buf[160];
        snprintf(buf, sizeof buf, "strata.Volume: %llu active voxels, voxel %g m",
                 (unsigned long long)strata_volume_voxel_count(u->v), strata_volume_voxel_size(u->v));
        lua_pushstring(L, buf);
    }
    return 1;
}

/* {voxel = metres (required), band = half-width in voxels (default 3, >= 1)} */
static void read_volume_opts(lua_State *L, int idx, const char *what, strata_volume_opts *o) {
    if (lua_isnoneornil(L, idx)) strata_lua_error(L, "%s: options {voxel = size in metres} are required", what);
    strata_lua_check_keys(L, idx, what, STRATA_KEYS("voxel", "band", "fill", "thickness"), 0);
    lua_getfield(L, idx, "voxel");
    int missing = lua_isnil(L, -1);
    lua_pop(L, 1);
    if (missing) strata_lua_error(L, "%s: 'voxel' (the voxel size in metres) is required", what);
    o->voxel_size = strata_lua_opt_number(L, idx, "voxel", 0);
    o->band = strata_lua_opt_number(L, idx, "band", 3);
    if (!(o->band >= 1)) strata_lua_error(L, "%s: 'band' must be at least 1 voxel (got %f)", what, o->band);
    lua_getfield(L, idx, "fill");
    if (!lua_isnil(L, -1)) {
        const char *f = lua_type(L, -1) == LUA_TSTRING ? lua_tostring(L, -1) : NULL;
        if (f && strcmp(f, "closed") == 0) o->fill = STRATA_FILL_CLOSED;
        else if (f && strcmp(f, "winding") == 0) o->fill = STRATA_FILL_WINDING;
        else if (f && strcmp(f, "shell") == 0) o->fill = STRATA_FILL_SHELL;
        else strata_lua_error(L, "%s: 'fill' must be \"closed\", \"winding\" or \"shell\" (got %s)", what,
                              luaL_tolstring(L, -1, NULL));
    }
    lua_pop(L, 1);
    o->thickness = strata_lua_opt_number(L, idx, "thickness", 0);
    if (!(o->thickness >= 0) || !isfinite(o->thickness))
        strata_lua_error(L, "%s: 'thickness' must be a finite number of metres >= 0 (got %f)", what, o->thickness);
    if (o->thickness > 0 && o->fill != STRATA_FILL_SHELL)
        strata_lua_error(L, "%s: 'thickness' applies only to fill = \"shell\"", what);
}

/* S.volume.from_mesh(mesh, {voxel = m, band = voxels, fill = "closed"|"winding"|"shell", thickness = m}) */
int strata_lua_volume_from_mesh(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    strata_volume_opts o = {0};
    read_volume_opts(L, 2, "volume.from_mesh", &o);
    strata_volume *v = NULL;
    strata_context *ctx = strata_lua_ctx(L);
    strata_vdb_set_threads(strata_context_threads(ctx));
    if (strata_volume_from_mesh(ctx, g, &o, &v)) return strata_lua_raise(L);
    strata_lua_push_volume(L, v);
    return 1;
}

/* An estimated count as a Lua number: an integer while every whole number up
 * to it is exact in a double (2^53, well inside lua_Integer), else a float
 * (ceil of the estimate). A cast of a double past the integer range is
 * undefined and gave negative byte counts for huge estimates. */
static void push_count(lua_State *L, double x) {
    double c = ceil(x);
    if (c <= 9007199254740992.0) lua_pushinteger(L, (lua_Integer)c);
    else lua_pushnumber(L, (lua_Number)c);
}

/* S.volume.estimate(mesh, {voxel, band}) -> voxels, bytes */
int strata_lua_volume_estimate(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    strata_volume_opts o = {0};
    read_volume_opts(L, 2, "volume.estimate", &o);
    double voxels, bytes;
    if (strata_volume_estimate(strata_lua_ctx(L), g, &o, &voxels, &bytes)) return strata_lua_raise(L);
    if (!(voxels >= 0) || !(bytes >= 0) || !isfinite(voxels) || !isfinite(bytes))
        return luaL_error(L, "volume.estimate: the estimate is not a finite number (%f voxels, %f bytes)", voxels,
                          bytes);
    /* whole numbers: they are counts, even though estimated */
    push_count(L, voxels);
    push_count(L, bytes);
    return 2;
}

int strata_lua_volume_load(lua_State *L) {
    strata_volume *v = NULL;
    const char *path = luaL_checkstring(L, 1);
    strata_lua_check_read(L, "volume.load", path);
    if (strata_volume_load(strata_lua_ctx(L), path, &v)) return strata_lua_raise(L);
    strata_lua_push_volume(L, v);
    return 1;
}

/* to_mesh{resolution = k, offset = metres, adaptivity = 0..1} */
static int l_to_mesh(lua_State *L) {
    strata_volume *v = check(L, 1);
    strata_lua_check_keys(L, 2, "to_mesh", STRATA_KEYS("resolution", "offset", "adaptivity"), 0);
    strata_to_mesh_opts o = {strata_lua_opt_number(L, 2, "offset", 0), strata_lua_opt_number(L, 2, "adaptivity", 0),
                             strata_lua_opt_number(L, 2, "resolution", 1)};
    if (o.adaptivity < 0 || o.adaptivity > 1) strata_lua_error(L, "to_mesh: adaptivity must be in [0, 1] (got %f)", o.adaptivity);
    strata_geo *g = NULL;
    strata_context *ctx = strata_lua_ctx(L);
    strata_vdb_set_threads(strata_context_threads(ctx));
    if (strata_volume_to_mesh(ctx, v, &o, &g)) return strata_lua_raise(L);
    strata_lua_push_geo(L, g);
    return 1;
}

/* v:union(other, {smooth = r}), v:subtract(...), v:intersect(...): a new volume. */
static int csg(lua_State *L, strata_csg_op op, const char *what) {
    strata_volume *a = check(L, 1), *b = check(L, 2);
    strata_lua_check_keys(L, 3, what, STRATA_KEYS("smooth"), 0);
    double r = strata_lua_opt_number(L, 3, "smooth", 0);
    strata_volume *v = NULL;
    strata_context *ctx = strata_lua_ctx(L);
    strata_vdb_set_threads(strata_context_threads(ctx));
    if (strata_volume_csg(ctx, a, b, op, r, &v)) return strata_lua_raise(L);
    strata_lua_push_volume(L, v);
    return 1;
}
static int l_union(lua_State *L) { return csg(L, STRATA_CSG_UNION, "union"); }
static int l_subtract(lua_State *L) { return csg(L, STRATA_CSG_SUBTRACT, "subtract"); }
static int l_intersect(lua_State *L) { return csg(L, STRATA_CSG_INTERSECT, "intersect"); }

/* v:offset(metres) or v:offset{distance = metres}: > 0 grows the solid. */
static int l_offset(lua_State *L) {
    strata_volume *v = check(L, 1);
    double d;
    if (lua_istable(L, 2)) {
        strata_lua_check_keys(L, 2, "offset", STRATA_KEYS("distance"), 0);
        lua_getfield(L, 2, "distance");
        int missing = lua_isnil(L, -1);
        lua_pop(L, 1);
        if (missing) strata_lua_error(L, "offset: 'distance' (metres, > 0 grows) is required");
        d = strata_lua_opt_number(L, 2, "distance", 0);
    } else if (lua_type(L, 2) == LUA_TNUMBER) {
        d = lua_tonumber(L, 2);
    } else {
        return strata_lua_error(L, "offset: expected a distance in metres or {distance = metres}, got %s",
                                luaL_typename(L, 2));
    }
    strata_volume *r = NULL;
    strata_context *ctx = strata_lua_ctx(L);
    strata_vdb_set_threads(strata_context_threads(ctx));
    if (strata_volume_offset(ctx, v, d, &r)) return strata_lua_raise(L);
    strata_lua_push_volume(L, r);
    return 1;
}

/* v:smooth{method = "mean" | "gaussian", iterations = 1, width = 1} */
static int l_smooth(lua_State *L) {
    strata_volume *v = check(L, 1);
    strata_lua_check_keys(L, 2, "smooth", STRATA_KEYS("method", "iterations", "width"), 0);
    strata_volume_smooth_opts o = {STRATA_VOLUME_SMOOTH_MEAN_CURVATURE, 1, 1};
    if (lua_istable(L, 2)) {
        lua_getfield(L, 2, "method");
        if (!lua_isnil(L, -1)) {
            const char *m = lua_tostring(L, -1);
            if (lua_type(L, -1) != LUA_TSTRING) strata_lua_error(L, "smooth: 'method' must be \"mean\" or \"gaussian\"");
            else if (!strcmp(m, "mean")) o.method = STRATA_VOLUME_SMOOTH_MEAN_CURVATURE;
            else if (!strcmp(m, "gaussian")) o.method = STRATA_VOLUME_SMOOTH_GAUSSIAN;
            else strata_lua_error(L, "smooth: unknown method '%s' (use \"mean\" or \"gaussian\")", m);
        }
        lua_pop(L, 1);
        double it = strata_lua_opt_number(L, 2, "iterations", 1), w = strata_lua_opt_number(L, 2, "width", 1);
        if (!(it >= 1 && it <= 1000 && it == floor(it)))
            strata_lua_error(L, "smooth: 'iterations' must be a whole number in [1, 1000] (got %f)", it);
        if (!(w >= 1 && w <= 1000 && w == floor(w)))
            strata_lua_error(L, "smooth: 'width' must be a whole number of voxels >= 1 (got %f)", w);
        o.iterations = (int)it;
        o.width = (int)w;
    }
    strata_volume *r = NULL;
    strata_context *ctx = strata_lua_ctx(L);
    strata_vdb_set_threads(strata_context_threads(ctx));
    if (strata_volume_smooth(ctx, v, &o, &r)) return strata_lua_raise(L);
    strata_lua_push_volume(L, r);
    return 1;
}

/* v:noise{amplitude = metres, frequency = f or {fx, fy, fz}, octaves = 5,
 * lacunarity = 2, gain = 0.5, seed = 0}: fBm added to the signed distance
 * (world-position keyed, so tiles with one seed agree). Defaults as
 * displace_noise (l_geo.c) except the frequency: 0.1 cycles per metre, rock
 * scale rather than terrain scale. */
static int l_noise(lua_State *L) {
    strata_volume *v = check(L, 1);
    luaL_checktype(L, 2, LUA_TTABLE);
    strata_lua_check_keys(L, 2, "noise", STRATA_KEYS("amplitude", "frequency", "octaves", "lacunarity", "gain", "seed"), 0);
    lua_getfield(L, 2, "amplitude");
    int missing = lua_isnil(L, -1);
    lua_pop(L, 1);
    if (missing) strata_lua_error(L, "noise: 'amplitude' (metres) is required");
    strata_volume_noise_opts o = {0};
    o.amplitude = strata_lua_opt_number(L, 2, "amplitude", 0);
    o.frequency[0] = o.frequency[1] = o.frequency[2] = 0.1;
    strata_lua_opt_vec(L, 2, "frequency", o.frequency, 3);
    o.octaves = strata_lua_opt_integer(L, 2, "octaves", 5);
    o.lacunarity = strata_lua_opt_number(L, 2, "lacunarity", 2);
    o.gain = strata_lua_opt_number(L, 2, "gain", 0.5);
    if (o.octaves < 1 || o.octaves > 16) strata_lua_error(L, "noise: octaves must be 1 to 16 (got %d)", o.octaves);
    /* 0 means "default" in the C options; from Lua it is a mistake */
    if (!(o.lacunarity > 0) || !(o.gain > 0)) strata_lua_error(L, "noise: lacunarity and gain must be > 0");
    lua_getfield(L, 2, "seed");
    if (!lua_isnil(L, -1)) {
        int ok;
        o.seed = (uint64_t)lua_tointegerx(L, -1, &ok);
        if (!ok) strata_lua_error(L, "noise: option 'seed' must be a whole number, got %s", luaL_tolstring(L, -1, NULL));
    }
    lua_pop(L, 1);
    strata_volume *r = NULL;
    strata_context *ctx = strata_lua_ctx(L);
    strata_vdb_set_threads(strata_context_threads(ctx));
    if (strata_volume_noise(ctx, v, &o, &r)) return strata_lua_raise(L);
    strata_lua_push_volume(L, r);
    return 1;
}

static int l_voxel_count(lua_State *L) { lua_pushinteger(L, (lua_Integer)strata_volume_voxel_count(check(L, 1))); return 1; }
static int l_voxel_size(lua_State *L) { lua_pushnumber(L, strata_volume_voxel_size(check(L, 1))); return 1; }
static int l_band(lua_State *L) { lua_pushnumber(L, strata_volume_band(check(L, 1))); return 1; }
static int l_memory(lua_State *L) { lua_pushinteger(L, (lua_Integer)strata_volume_memory_bytes(check(L, 1))); return 1; }

static int l_bounds(lua_State *L) {
    double mn[3], mx[3];
    strata_volume_bounds(check(L, 1), mn, mx);
    strata_lua_push_vec3(L, mn);
    strata_lua_push_vec3(L, mx);
    return 2;
}

static int l_hash(lua_State *L) {
    uint64_t h;
    if (strata_volume_hash(strata_lua_ctx(L), check(L, 1), &h) != STRATA_OK) return strata_lua_raise(L);
    strata_lua_push_hash(L, h);
    return 1;
}

static int l_save(lua_State *L) {
    strata_volume *v = check(L, 1);
    const char *path = luaL_checkstring(L, 2);
    strata_lua_check_write(L, "volume:save", path);
    if (strata_volume_save(strata_lua_ctx(L), v, path)) return strata_lua_raise(L);
    lua_settop(L, 1);
    return 1;
}

void strata_lua_open_volume(lua_State *L) {
    static const luaL_Reg methods[] = {
        {"to_mesh", l_to_mesh}, {"union", l_union}, {"subtract", l_subtract}, {"intersect", l_intersect},
        {"offset", l_offset}, {"smooth", l_smooth}, {"noise", l_noise}, {"voxel_count", l_voxel_count}, {"voxel_size", l_voxel_size}, {"band", l_band},
        {"memory", l_memory}, {"bounds", l_bounds}, {"hash", l_hash}, {"save", l_save}, {NULL, NULL}};
    luaL_newmetatable(L, STRATA_VOLUME_MT);
    luaL_newlib(L, methods);
    lua_setfield(L, -2, "__index");
    lua_pushcfunction(L, l_gc); lua_setfield(L, -2, "__gc");
    lua_pushcfunction(L, l_gc); lua_setfield(L, -2, "__close");
    lua_pushcfunction(L, l_tostring); lua_setfield(L, -2, "__tostring");
    lua_pop(L, 1);
}
