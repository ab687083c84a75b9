/*
 * The Lua layer: the only code that touches lua_State. One l_<type>.c per type;
 * host.c sets up the state, the embedded standard library and runs recipes.
 * Bridges and core never raise Lua errors; this layer turns a strata_status
 * into a Lua error naming the recipe file and line (strata_lua_raise).
 */
#ifndef STRATA_LSTRATA_H
#define STRATA_LSTRATA_H

#include <lua.h>
#include <lauxlib.h>
#include "core/core.h"
#include "geo/geo.h"
#include "bridge/vdb.h"

#define STRATA_MESH_MT "strata.Mesh"
#define STRATA_POINTS_MT "strata.Points"
#define STRATA_CURVE_MT "strata.Curve"
#define STRATA_VOLUME_MT "strata.Volume"
#define STRATA_ARRAY_MT "strata.Array"

typedef struct lgeo { strata_geo *g; } lgeo;
typedef struct lvolume { strata_volume *v; } lvolume;
typedef struct larray {
    strata_buffer *buf;   /* n * comps * 4 bytes, shared copy-on-write */
    size_t n;
    int comps;
    strata_attr_type type;
} larray;

/* The context of this Lua state (created by the host). */
strata_context *strata_lua_ctx(lua_State *L);
void strata_lua_set_ctx(lua_State *L, strata_context *ctx);
/* Raises a Lua error "file:line: message" where file:line is the innermost
 * frame of the user's recipe (frames of the embedded library are skipped). */
int strata_lua_error(lua_State *L, const char *fmt, ...);
/* Raises the context's last error (call right after a failing core call). */
int strata_lua_raise(lua_State *L);
/* Pushes "file:line" of the innermost user frame (or "?"). */
void strata_lua_where(lua_State *L);

/* Pushes a 64-bit hash as 16 hex digits. */
void strata_lua_push_hash(lua_State *L, uint64_t h);
/* Pushes {x, y, z}. */
void strata_lua_push_vec3(lua_State *L, const double v[3]);

/* types */
void strata_lua_open_geo(lua_State *L);     /* metatables, and Geometry.* / Mesh.* into the core table */
void strata_lua_open_array(lua_State *L);   /* the metatable, and Array.* into the core table */
void strata_lua_open_volume(lua_State *L);  /* the metatable, and S.volume.* / Volume.* into the core table */
strata_geo *strata_lua_check_geo(lua_State *L, int idx);
strata_geo *strata_lua_check_mesh(lua_State *L, int idx);
larray *strata_lua_check_array(lua_State *L, int idx);
/* One float per point from an Array or a point attribute name at idx (errors
 * name display and option); may leave a userdata on the stack holding the values. */
const float *strata_lua_point_floats(lua_State *L, int idx, const strata_geo *g, const char *display,
                                     const char *option);

/* ---- the operation registry (lua/strata/registry.lua, docs/lua-api.md) ----
 * Every Lua-visible operation is declared once, in lua/strata/ops_*.lua: its
 * kind, options (type, default, unit, range, doc) and returns. The registry's
 * one parser checks the recipe's option table and hands the C function a
 * normalised table: every declared option present (or nil when it has no
 * default), of the declared type, in range, vectors expanded to n numbers,
 * a plain table (no metatables). So a binding reads its options with the
 * getters below and neither defaults nor checks them again.
 * The getters raise "internal: ..." when a field is missing or mistyped: that
 * is a mismatch between a declaration and its binding, never a user error. */
double strata_lua_get_number(lua_State *L, int idx, const char *name);
lua_Integer strata_lua_get_integer(lua_State *L, int idx, const char *name);
int strata_lua_get_bool(lua_State *L, int idx, const char *name);
const char *strata_lua_get_string(lua_State *L, int idx, const char *name); /* NULL when nil */
void strata_lua_get_vec(lua_State *L, int idx, const char *name, double *out, int n);
void strata_lua_get_vecf(lua_State *L, int idx, const char *name, float *out, int n);
int strata_lua_has(lua_State *L, int idx, const char *name); /* field present (not nil) */
/* Sets fns into the table on top of the stack under their names, raising at
 * start-up when a name is already there (a C binding registered twice). The
 * names are the registry's implementation names, "Kind.name" for methods
 * ("Mesh.subdivide", "Geometry.set", "Volume.smooth") and "S.name" for module
 * functions ("S.box", "S.volume.from_mesh"). */
void strata_lua_register(lua_State *L, const luaL_Reg *fns);
/* core.typeof(v) and core.set_methods(kind, table), for lua/strata/registry.lua */
int strata_lua_typeof(lua_State *L);
int strata_lua_set_methods(lua_State *L);
int strata_lua_abspath(lua_State *L);
/* _retain(mesh) -> a new userdata holding a copy-on-write clone (what a preview keeps) */
int strata_lua_retain(lua_State *L);

/* Userdata first, object second (liolib's order): push the empty userdata,
 * pass its slot as the out-parameter of the core call, then mark it ready.
 * If Lua cannot allocate, nothing was made yet; if the call fails, __gc
 * releases whatever the slot holds. */
strata_geo **strata_lua_new_geo(lua_State *L);          /* pushes; *slot = NULL */
void strata_lua_geo_ready(lua_State *L, int idx);        /* sets the metatable of *slot's kind */
strata_volume **strata_lua_new_volume(lua_State *L);
larray *strata_lua_new_array(lua_State *L);              /* buf NULL, n 0; fill then use */

/* Families of operations (one l_<family>.c each). Called with the strata.core
 * table on top of the stack; each registers its functions in it under their
 * implementation names (strata_lua_register); lua/strata/ops_<family>.lua
 * declares them. */
void strata_lua_open_curve(lua_State *L);  /* l_curve.c: curves, profiles, sweeps */
void strata_lua_open_rays(lua_State *L);   /* l_rays.c: projection, stamping, distances */
void strata_lua_open_surface(lua_State *L); /* l_surface.c: fuse, keep_sourced */
void strata_lua_open_noise(lua_State *L);   /* l_noise.c: the noise library, displacement */
void strata_lua_open_detail(lua_State *L);  /* l_detail.c: primitives, subdivision */
void strata_lua_open_edit(lua_State *L);    /* l_edit.c: transform, slice, select, delete, group masks */
void strata_lua_open_game(lua_State *L);    /* l_game.c: reduction and UVs (the game mesh) */
void strata_lua_open_color(lua_State *L);   /* l_color.c: ambient occlusion, sun light */
void strata_lua_open_attr(lua_State *L);    /* l_attr.c: attribute maths over the mesh (smoothing, curvature, slope) */
void strata_lua_open_image(lua_State *L);   /* l_image.c: painted masks (an image read through the UVs), mask packing */
void strata_lua_open_scatter(lua_State *L); /* l_scatter.c: rule-based scattering, curve placement, proxies */
void strata_lua_open_export(lua_State *L);  /* l_export.c: engine exports (instances, T3D, glTF instancing, USD) */
void strata_lua_open_tiles(lua_State *L);   /* l_tiles.c: cutting a level into tiles */
void strata_lua_open_carve(lua_State *L);   /* l_carve.c: regional carving (S.carve) */
void strata_lua_open_cache(lua_State *L);   /* l_cache.c: the stage cache's packing, hashing and files */

/* ---- what a recipe may load and touch (l_sandbox.c) ---- */
typedef struct strata_sandbox {
    int enabled;                    /* --sandbox */
    const char *recipe_dir;         /* realpaths, or NULL */
    const char *out_dir;
    const char *write_root;         /* the staging folder: the only place a sandboxed recipe writes */
    const char *const *read_roots;  /* files or folders given on the command line */
    int nread;
} strata_sandbox;
/* The sandbox settings of this state (sb must outlive the state). */
void strata_lua_set_sandbox(lua_State *L, const strata_sandbox *sb);
/* Raise "what: sandbox: reading 'path' is not allowed ..." when sandboxed and
 * path lies outside what the recipe may read / write; no-ops otherwise. Every
 * binding that opens a file calls one of them first. */
void strata_lua_check_read(lua_State *L, const char *what, const char *path);
void strata_lua_check_write(lua_State *L, const char *what, const char *path);
/* Replaces load, loadfile, dofile and require's Lua searcher with text-only
 * versions (always: bytecode is never loaded). Call after luaL_openlibs. */
void strata_lua_text_only(lua_State *L);
/* Pushes the sandbox's environment for the recipe's chunks: made by the first
 * call (after strata_lua_text_only and strata_lua_set_sandbox), then the same. */
void strata_lua_push_sandbox_env(lua_State *L);

/* package.preload: strata.core and the embedded lua/strata modules (host.c) */
void strata_lua_preload(lua_State *L);

/* the raw C module "strata.core" */
int luaopen_strata_core(lua_State *L);

#endif
