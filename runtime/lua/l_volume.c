/* strata.Volume: an OpenVDB level set behind the C bridge.
 * Every operation is declared, documented and checked in
 * lua/strata/ops_volume.lua; these functions receive (self, positional
 * arguments..., the registry's normalised options table) and read the options
 * without defaulting or checking them again (the bridge still validates what
 * it needs itself). Each result's userdata is made before the bridge call
 * that allocates into it (strata_lua_new_volume / strata_lua_new_geo). */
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

/* The registry has checked the type; a volume can still have been released
 * by `<close>`, which only the slot knows. */
static strata_volume *check(lua_State *L, int idx, const char *what) {
    lvolume *u = luaL_checkudata(L, idx, STRATA_VOLUME_MT);
    if (!u->v) strata_lua_error(L, "%s: released strata.Volume (closed with <close>)", what);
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

/* the options from_mesh and estimate share: voxel, band, fill, thickness */
static void read_volume_opts(lua_State *L, int idx, strata_volume_opts *o) {
    memset(o, 0, sizeof *o);
    o->voxel_size = strata_lua_get_number(L, idx, "voxel");
    o->band = strata_lua_get_number(L, idx, "band");
    const char *f = strata_lua_get_string(L, idx, "fill");
    if (f && !strcmp(f, "winding")) o->fill = STRATA_FILL_WINDING;
    else if (f && !strcmp(f, "shell")) o->fill = STRATA_FILL_SHELL;
    else if (f && !strcmp(f, "closed")) o->fill = STRATA_FILL_CLOSED;
    else strata_lua_error(L, "internal: volume fill");
    /* absent: the bridge's default (2 voxels); an explicit value is > 0 (declared) */
    o->thickness = strata_lua_has(L, idx, "thickness") ? strata_lua_get_number(L, idx, "thickness") : 0;
}

/* S.volume.from_mesh(mesh, o) */
static int l_from_mesh(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    strata_volume_opts o;
    read_volume_opts(L, 2, &o);
    strata_volume **out = strata_lua_new_volume(L);
    if (strata_volume_from_mesh(strata_lua_ctx(L), g, &o, out)) return strata_lua_raise(L);
    return 1;
}

/* S.volume.from_heightfield(ground, o): depth and bottom are optional and
 * exclusive (checked by the declaration); absent ones reach the bridge as 0 /
 * not set, which take its defaults (depth 20 m, the grid's rectangle). */
static int l_from_heightfield(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    strata_heightfield_opts o;
    memset(&o, 0, sizeof o);
    o.voxel_size = strata_lua_get_number(L, 2, "voxel");
    o.band = strata_lua_get_number(L, 2, "band");
    if (strata_lua_has(L, 2, "depth")) o.depth = strata_lua_get_number(L, 2, "depth");
    if (strata_lua_has(L, 2, "bottom")) {
        o.has_bottom = 1;
        o.bottom = strata_lua_get_number(L, 2, "bottom");
    }
    if (strata_lua_has(L, 2, "min")) {
        o.has_min = 1;
        strata_lua_get_vec(L, 2, "min", o.min, 2);
    }
    if (strata_lua_has(L, 2, "max")) {
        o.has_max = 1;
        strata_lua_get_vec(L, 2, "max", o.max, 2);
    }
    strata_volume **out = strata_lua_new_volume(L);
    if (strata_volume_from_heightfield(strata_lua_ctx(L), g, &o, out)) return strata_lua_raise(L);
    return 1;
}

/* _volume_from_mesh_unrenormalised(mesh, voxel, band): internal, the tests'
 * and the bench's reference (vdb.h) */
static int l_from_mesh_unrenormalised(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    double voxel = luaL_checknumber(L, 2), band = luaL_optnumber(L, 3, 3);
    strata_volume **out = strata_lua_new_volume(L);
    if (strata_volume_from_mesh_unrenormalised(strata_lua_ctx(L), g, voxel, band, out)) return strata_lua_raise(L);
    return 1;
}

/* _volume_compare(a, b, near, min, max, absolute) -> {both, compared, only_a,
 * only_b, sign_differs, max_difference, mean_difference}: internal (tests and
 * bench/bench_heightfield.lua, strata_volume_compare in vdb.h); near in
 * metres around b's surface (nil: all), min/max {x, y, z} (nil: everywhere),
 * absolute: compare |a| with |b|. */
static int l_volume_compare(lua_State *L) {
    strata_volume *a = check(L, 1, "_volume_compare"), *b = check(L, 2, "_volume_compare");
    strata_volume_compare_opts o;
    memset(&o, 0, sizeof o);
    o.near = luaL_optnumber(L, 3, 0);
    if (!lua_isnoneornil(L, 4) || !lua_isnoneornil(L, 5)) {
        luaL_checktype(L, 4, LUA_TTABLE);
        luaL_checktype(L, 5, LUA_TTABLE);
        o.has_box = 1;
        for (int k = 0; k < 3; k++) {
            lua_rawgeti(L, 4, k + 1);
            o.min[k] = luaL_checknumber(L, -1);
            lua_rawgeti(L, 5, k + 1);
            o.max[k] = luaL_checknumber(L, -1);
            lua_pop(L, 2);
        }
    }
    o.absolute = lua_toboolean(L, 6);
    strata_volume_comparison c;
    if (strata_volume_compare(strata_lua_ctx(L), a, b, &o, &c)) return strata_lua_raise(L);
    lua_createtable(L, 0, 7);
    lua_pushinteger(L, (lua_Integer)c.both); lua_setfield(L, -2, "both");
    lua_pushinteger(L, (lua_Integer)c.compared); lua_setfield(L, -2, "compared");
    lua_pushinteger(L, (lua_Integer)c.only_a); lua_setfield(L, -2, "only_a");
    lua_pushinteger(L, (lua_Integer)c.only_b); lua_setfield(L, -2, "only_b");
    lua_pushinteger(L, (lua_Integer)c.sign_differs); lua_setfield(L, -2, "sign_differs");
    lua_pushnumber(L, c.max_difference); lua_setfield(L, -2, "max_difference");
    lua_pushnumber(L, c.mean_difference); lua_setfield(L, -2, "mean_difference");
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

/* S.volume.estimate(mesh, o) -> {voxels, bytes, voxel, band, fill, thickness} */
static int l_estimate(lua_State *L) {
    strata_geo *g = strata_lua_check_mesh(L, 1);
    strata_volume_opts o;
    read_volume_opts(L, 2, &o);
    double voxels, bytes;
    if (strata_volume_estimate(strata_lua_ctx(L), g, &o, &voxels, &bytes)) return strata_lua_raise(L);
    if (!(voxels >= 0) || !(bytes >= 0) || !isfinite(voxels) || !isfinite(bytes))
        return strata_lua_error(L, "S.volume.estimate: the estimate is not a finite number (%f voxels, %f bytes)",
                                voxels, bytes);
    lua_createtable(L, 0, 6);
    /* whole numbers: they are counts, even though estimated */
    push_count(L, voxels); lua_setfield(L, -2, "voxels");
    push_count(L, bytes); lua_setfield(L, -2, "bytes");
    /* what the estimate was made for, as from_mesh would build it */
    lua_pushnumber(L, o.voxel_size); lua_setfield(L, -2, "voxel");
    lua_pushnumber(L, o.band); lua_setfield(L, -2, "band");
    lua_pushstring(L, strata_lua_get_string(L, 2, "fill")); lua_setfield(L, -2, "fill");
    if (o.fill == STRATA_FILL_SHELL) {
        /* the bridge's default when absent: two voxels */
        lua_pushnumber(L, o.thickness > 0 ? o.thickness : 2 * o.voxel_size);
        lua_setfield(L, -2, "thickness");
    }
    return 1;
}

/* S.volume.load(path): path already resolved against the recipe's folder */
static int l_load(lua_State *L) {
    const char *path = luaL_checkstring(L, 1);
    strata_lua_check_read(L, "S.volume.load", path);
    strata_volume **out = strata_lua_new_volume(L);
    if (strata_volume_load(strata_lua_ctx(L), path, out)) return strata_lua_raise(L);
    return 1;
}

/* v:to_mesh(o) */
static int l_to_mesh(lua_State *L) {
    strata_volume *v = check(L, 1, "volume:to_mesh");
    strata_to_mesh_opts o = {strata_lua_get_number(L, 2, "offset"), strata_lua_get_number(L, 2, "adaptivity"),
                             strata_lua_get_number(L, 2, "resolution"), NULL, 0,
                             strata_lua_get_number(L, 2, "detail_distance")};
    /* detail = {Volume, ...}: the volumes stay referenced by the options
     * table for the call; the pointer array lives in a userdata on the stack */
    const strata_volume **detail = NULL;
    if (lua_istable(L, 2) && lua_getfield(L, 2, "detail") == LUA_TTABLE) {
        const int list = lua_gettop(L);
        const size_t n = (size_t)luaL_len(L, list);
        if (n > 0) {
            detail = lua_newuserdatauv(L, n * sizeof *detail, 0);
            for (size_t i = 0; i < n; i++) {
                lua_geti(L, list, (lua_Integer)i + 1);
                if (!luaL_testudata(L, -1, STRATA_VOLUME_MT))
                    strata_lua_error(L, "volume:to_mesh: option 'detail' item %d is a %s, not a strata.Volume", (int)i + 1,
                                     luaL_typename(L, -1));
                detail[i] = check(L, -1, "volume:to_mesh");
                lua_pop(L, 1);
            }
            o.detail = detail;
            o.ndetail = n;
        }
    }
    strata_geo **out = strata_lua_new_geo(L);
    if (strata_volume_to_mesh(strata_lua_ctx(L), v, &o, out)) return strata_lua_raise(L); /* always a Mesh */
    return 1;
}

/* v:union(w, o), v:subtract(w, o), v:intersect(w, o): a new volume. */
static int csg(lua_State *L, strata_csg_op op, const char *what) {
    strata_volume *a = check(L, 1, what), *b = check(L, 2, what);
    double r = strata_lua_get_number(L, 3, "smooth");
    strata_volume **out = strata_lua_new_volume(L);
    if (strata_volume_csg(strata_lua_ctx(L), a, b, op, r, out)) return strata_lua_raise(L);
    return 1;
}
static int l_union(lua_State *L) { return csg(L, STRATA_CSG_UNION, "volume:union"); }
static int l_subtract(lua_State *L) { return csg(L, STRATA_CSG_SUBTRACT, "volume:subtract"); }
static int l_intersect(lua_State *L) { return csg(L, STRATA_CSG_INTERSECT, "volume:intersect"); }

/* v:offset(o): v:offset(2) reaches here as {distance = 2} (the declaration's shorthand) */
static int l_offset(lua_State *L) {
    strata_volume *v = check(L, 1, "volume:offset");
    double d = strata_lua_get_number(L, 2, "distance");
    strata_volume **out = strata_lua_new_volume(L);
    if (strata_volume_offset(strata_lua_ctx(L), v, d, out)) return strata_lua_raise(L);
    return 1;
}

/* v:smooth(o) */
static int l_smooth(lua_State *L) {
    strata_volume *v = check(L, 1, "volume:smooth");
    strata_volume_smooth_opts o;
    memset(&o, 0, sizeof o);
    const char *m = strata_lua_get_string(L, 2, "method");
    if (m && !strcmp(m, "mean")) o.method = STRATA_VOLUME_SMOOTH_MEAN_CURVATURE;
    else if (m && !strcmp(m, "gaussian")) o.method = STRATA_VOLUME_SMOOTH_GAUSSIAN;
    else strata_lua_error(L, "internal: volume smooth method");
    o.iterations = (int)strata_lua_get_integer(L, 2, "iterations");
    o.width = (int)strata_lua_get_integer(L, 2, "width");
    strata_volume **out = strata_lua_new_volume(L);
    if (strata_volume_smooth(strata_lua_ctx(L), v, &o, out)) return strata_lua_raise(L);
    return 1;
}

/* v:noise(o): fBm added to the signed distance */
static int l_noise(lua_State *L) {
    strata_volume *v = check(L, 1, "volume:noise");
    strata_volume_noise_opts o;
    memset(&o, 0, sizeof o);
    o.amplitude = strata_lua_get_number(L, 2, "amplitude");
    strata_lua_get_vec(L, 2, "frequency", o.frequency, 3);
    o.octaves = (int)strata_lua_get_integer(L, 2, "octaves");
    o.lacunarity = strata_lua_get_number(L, 2, "lacunarity");
    o.gain = strata_lua_get_number(L, 2, "gain");
    o.seed = (uint64_t)strata_lua_get_integer(L, 2, "seed"); /* negative seeds wrap, as before */
    strata_volume **out = strata_lua_new_volume(L);
    if (strata_volume_noise(strata_lua_ctx(L), v, &o, out)) return strata_lua_raise(L);
    return 1;
}

static int l_voxel_count(lua_State *L) {
    lua_pushinteger(L, (lua_Integer)strata_volume_voxel_count(check(L, 1, "volume:voxel_count")));
    return 1;
}
static int l_voxel_size(lua_State *L) {
    lua_pushnumber(L, strata_volume_voxel_size(check(L, 1, "volume:voxel_size")));
    return 1;
}
static int l_band(lua_State *L) {
    lua_pushnumber(L, strata_volume_band(check(L, 1, "volume:band")));
    return 1;
}
static int l_memory(lua_State *L) {
    lua_pushinteger(L, (lua_Integer)strata_volume_memory_bytes(check(L, 1, "volume:memory")));
    return 1;
}

static int l_bounds(lua_State *L) {
    double mn[3], mx[3];
    strata_volume_bounds(check(L, 1, "volume:bounds"), mn, mx);
    strata_lua_push_vec3(L, mn);
    strata_lua_push_vec3(L, mx);
    return 2;
}

static int l_hash(lua_State *L) {
    uint64_t h;
    if (strata_volume_hash(strata_lua_ctx(L), check(L, 1, "volume:hash"), &h) != STRATA_OK) return strata_lua_raise(L);
    strata_lua_push_hash(L, h);
    return 1;
}

/* v:save(path) -> v (the path is written as given: S.out names the output folder) */
static int l_save(lua_State *L) {
    strata_volume *v = check(L, 1, "volume:save");
    const char *path = luaL_checkstring(L, 2);
    strata_lua_check_write(L, "volume:save", path);
    if (strata_volume_save(strata_lua_ctx(L), v, path)) return strata_lua_raise(L);
    lua_settop(L, 1);
    return 1;
}

/* Called with the strata.core table on top: makes the Volume metatable (its
 * __index is the registry's Volume method table, set by R.install) and
 * registers the bindings under their implementation names. */
void strata_lua_open_volume(lua_State *L) {
    static const luaL_Reg fns[] = {
        {"S.volume.from_mesh", l_from_mesh}, {"S.volume.estimate", l_estimate}, {"S.volume.load", l_load},
        {"S.volume.from_heightfield", l_from_heightfield}, {"_volume_compare", l_volume_compare},
        {"_volume_from_mesh_unrenormalised", l_from_mesh_unrenormalised},
        {"Volume.to_mesh", l_to_mesh}, {"Volume.union", l_union}, {"Volume.subtract", l_subtract},
        {"Volume.intersect", l_intersect}, {"Volume.offset", l_offset}, {"Volume.smooth", l_smooth},
        {"Volume.noise", l_noise}, {"Volume.voxel_count", l_voxel_count}, {"Volume.voxel_size", l_voxel_size},
        {"Volume.band", l_band}, {"Volume.memory", l_memory}, {"Volume.bounds", l_bounds}, {"Volume.hash", l_hash},
        {"Volume.save", l_save}, {NULL, NULL}};
    luaL_newmetatable(L, STRATA_VOLUME_MT);
    lua_pushcfunction(L, l_gc); lua_setfield(L, -2, "__gc");
    lua_pushcfunction(L, l_gc); lua_setfield(L, -2, "__close");
    lua_pushcfunction(L, l_tostring); lua_setfield(L, -2, "__tostring");
    lua_pop(L, 1);
    strata_lua_register(L, fns);
}
