/* The Lua bindings under allocation failures (issue 10: "userdata first,
 * object second"). A binding pushes its empty userdata before the core call
 * that allocates the C object (lstrata.h, strata_lua_new_geo and friends), so
 * a Lua allocation failure cannot leak a C object and a failing core call
 * leaves __gc to release the slot.
 *
 * For each snippet below (every kind of binding that creates an object), in a
 * Lua state made as the host makes it (lua_newstate with an allocator that goes
 * through strata_malloc / strata_realloc / strata_free, so the failure switch
 * reaches Lua's own allocations as well as the runtime's):
 *   - the snippet's setup runs once without failures and returns the operation
 *     under test (a function of no arguments returning a string, usually hashes);
 *   - the operation runs once normally (warm-up: first-use allocations of TBB,
 *     OpenVDB and the registry's caches happen here, not during the sweep);
 *   - sticky sweep: for n = 1, 2, 3, ... strata_alloc_fail_from(n) (allocation n
 *     and every later one fail), pcall the operation, strata_alloc_fail_after(0),
 *     full collection. Every run must fail with a Lua error string that says
 *     "memory" (Lua's "not enough memory" or a binding's "...: out of memory"),
 *     never crash, until n passes the operation's allocation count: that run
 *     succeeds and must give the warm-up's result;
 *   - single sweep: for the same n, strata_alloc_fail_after(n) (only allocation
 *     n fails, so the binding's own error path runs with memory to spare).
 *     When n is one of Lua's allocations, Lua would collect and retry it; the
 *     test's allocator makes Lua's later allocations fail too instead (see
 *     `heap`), so what is swept is the runtime's failures. A run whose runtime
 *     allocation failed must fail with "memory" in the message, or succeed with
 *     the warm-up's result (a swallowed failure must not change the output);
 *   - the state is closed and the heap must be back where it was before the
 *     state was made (glibc mallinfo2; see LEAK_TOLERANCE_EXACT).
 * Under AddressSanitizer the heap check is skipped and LeakSanitizer reports
 * whatever is still allocated at exit (tests/sanitize/lsan.supp).
 *
 * The context runs with 1 thread: the failure switch is per thread, so work
 * on other threads would never see a failure.
 *
 * The first n beyond 512 are stepped (every n/32-th) so the whole test stays
 * within a few seconds; the report line of each snippet gives the allocation
 * count and how many n were tried. A crash prints the snippet, the mode and n
 * before the process dies. */
#define _GNU_SOURCE
#include "testutil.h"
#include "lua/lstrata.h"
#include "io/io.h"
#include <lualib.h>
#include <malloc.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#if defined(__SANITIZE_ADDRESS__)
#define UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define UNDER_ASAN 1
#endif
#endif
#ifndef UNDER_ASAN
#define UNDER_ASAN 0
#endif
#if UNDER_ASAN
void __sanitizer_set_death_callback(void (*callback)(void));
#endif

/* Leaks are measured by glibc's count of bytes in use (mallinfo2().uordblks,
 * summed over every arena) after the state is closed, against the count before
 * it was made. glibc's per-thread caches (tcache) make that count move without
 * a leak: the up to 7 freed chunks of each small size a thread's cache holds
 * count as in use, and which chunks it holds differs from one moment to the
 * next (tens of KiB after closing a Lua state). So the test runs itself again
 * with the caches off and one arena (GLIBC_TUNABLES=glibc.malloc.tcache_count=0:
 * glibc.malloc.arena_max=1), and then the count is exact: a snippet that leaks
 * nothing comes back to the byte, so the tolerance is 0 (the smallest object a
 * binding can leak, a strata_buffer, is a 32-byte chunk). What remains is a
 * library's one-time lazy allocation (a TBB worker's first task: 656 or
 * 2912 bytes once per process, at a moment that depends on timing), which is
 * why a snippet that grew the heap is swept twice more and fails only when the
 * heap grew all three times. When the caches cannot be turned off (the re-run
 * failed), the tolerance is 48 KiB: a leak on every failing run of a sweep
 * (hundreds of runs) still shows, a leak at a few n does not
 * (AddressSanitizer's leak check finds those). */
#define LEAK_TOLERANCE_EXACT ((size_t)0)
#define LEAK_TOLERANCE_CACHED ((size_t)48 << 10)

#define DENSE_UNTIL 512   /* every n up to here, then every n/32-th */
#define MAX_N 400000      /* a snippet needing more allocations is reported, not swept to the end */

typedef struct snippet {
    const char *name;
    const char *needs; /* a Lua expression that must be true (under pcall), or NULL */
    const char *code;  /* setup; returns the operation: function() -> string */
} snippet;

/* HM_PATH, OBJ_PATH, PLY_PATH, GLB_PATH, VDB_PATH, SAVE_DIR are globals set
 * before the snippets run. */
static const snippet SNIPPETS[] = {
    {"S.grid", NULL,
     "return function() return S.grid { size = { 10, 10 }, cells = { 6, 6 } }:hash() end"},
    {"S.heightmap", NULL,
     "return function() return S.heightmap { path = HM_PATH, size = { 10, 10 }, height = { 0, 2 } }:hash() end"},
    {"S.mesh", NULL,
     "return function()\n"
     "  return S.mesh { points = { {0,0,0}, {1,0,0}, {1,0,1}, {0,0,1}, {2,0,0} }, faces = { {1,4,3,2}, {2,3,5} } }:hash()\n"
     "end"},
    {"S.points + S.curve", NULL,
     "return function()\n"
     "  return S.points { {0,0,0}, {1,2,3}, {4,5,6} }:hash() .. S.curve { {0,0,0}, {10,0,5}, {20,2,0}, closed = true }:hash()\n"
     "end"},
    {"S.box + S.sphere + S.torus", NULL,
     "return function()\n"
     "  return S.box { size = { 2, 1, 3 }, divisions = 2 }:hash() .. S.sphere { radius = 1, segments = 2 }:hash()\n"
     "    .. S.torus { major = 2, segments = 6, rings = 4 }:hash()\n"
     "end"},
    {"S.array + arithmetic", NULL,
     "local P = S.grid { size = { 4, 4 }, cells = { 4, 4 } }:attr 'P'\n"
     "return function()\n"
     "  local a, b = S.array(25, 3, 1), S.array { 1, 2, 3 }\n"
     "  local x = P * { 1, 2, 3 } + a - 1\n"
     "  local y = (x / 2) ^ 2\n"
     "  local z = (-y:component(1)):clamp(0, 1):remap(0, 1, 2, 3):abs()\n"
     "  local w = x:length():pow(2):min(3):max(1)\n"
     "  local s = x:sum()\n"
     "  local lo, hi = w:range()\n"
     "  local m = z:map(function(i, v) return v + i end)\n"
     "  local c = P:component(2)\n"
     "  c[1] = 5 -- copy on write\n"
     "  return S.hash { x, y, z, w, m, c, s, lo, hi, b:totable(), 2 - z, z * P }\n"
     "end"},
    {"geometry:attr / set / remove", NULL,
     "local g = S.grid { size = { 4, 4 }, cells = { 4, 4 } }\n"
     "return function()\n"
     "  local P = g:attr 'P'\n"
     "  local g2 = g:set('h', P:component(2) + 1)\n"
     "  local g3 = g2:set('c', 0.5, 'face', 3):set('w', S.array(g:face_count(), 1, 2))\n"
     "  return g3:remove('h'):hash() .. S.hash(g3:attributes()) .. S.hash(g3:attr('c', 'face'))\n"
     "end"},
    {"mesh:normals / triangulate / displace_noise / extrude / crop", NULL,
     "local g = S.grid { size = { 8, 8 }, cells = { 4, 4 } }\n"
     "local q = S.mesh { points = { {0,0,0}, {1,0,0}, {1,0,1}, {0,0,1} }, faces = { {1,4,3,2} } }\n"
     "return function()\n"
     "  local d = g:displace_noise { amplitude = 1, frequency = 0.2, seed = 1 }\n"
     "  local e = d:extrude { depth = 2 }\n"
     "  return S.hash(e:edges()) .. d:normals():hash() .. q:triangulate():hash()\n"
     "    .. e:crop { min = { -2, -2 }, max = { 2, 2 } }:hash()\n"
     "end"},
    {"S.curve + smooth + resample + sweep", NULL,
     "local c = S.curve { {0,0,0}, {10,0,5}, {20,2,0}, {30,0,10} }\n"
     "local prof = S.profile.u { width = 4, bank_height = 1, bank_width = 1 }\n"
     "return function()\n"
     "  local s = c:smooth { segments = 4 }\n"
     "  local r = s:resample { spacing = 2 }\n"
     "  return r:sweep(prof):hash() .. c:smooth { method = 'bezier', segments = 2 }:hash()\n"
     "end"},
    {"S.profile.* + sweep with caps, width and tilt", NULL,
     "local c = S.curve { {0,0,0}, {10,0,5}, {20,2,0} }:set('width', S.array { 1, 1.5, 1 }):set('tilt', S.array { 0, 10, 0 })\n"
     "return function()\n"
     "  local p1 = S.profile.flat { width = 4, segments = 2 }\n"
     "  local p2 = S.profile.circle { radius = 1, segments = 6 }\n"
     "  local p3 = S.profile.arch { width = 4, height = 3, thickness = 0.5, segments = 4 }\n"
     "  local r = c:smooth { segments = 2 }\n"
     "  return r:sweep(p1):hash() .. r:sweep(p2, { caps = true }):hash() .. r:sweep(p3, { caps = true }):hash()\n"
     "end"},
    {"mesh:subdivide", NULL,
     "local b = S.box { divisions = 1 }\n"
     "local t = S.box { divisions = 1 }:triangulate()\n"
     "return function()\n"
     "  local m, st = b:subdivide { levels = 2 }\n"
     "  local l = t:subdivide { scheme = 'loop' }\n"
     "  st.refine_s, st.build_s = nil, nil -- timings\n"
     "  return m:hash() .. S.hash(st) .. l:hash()\n"
     "end"},
    {"mesh:fuse", NULL,
     "local q = S.mesh { points = { {0,0,0}, {1,0,0}, {1,0,1}, {0,0,1}, {1,0,0}, {2,0,0}, {2,0,1}, {1,0,1} },\n"
     "                   faces = { {1,4,3,2}, {5,8,7,6} } }\n"
     "local g = S.grid { size = { 4, 4 }, cells = { 4, 4 } }\n"
     "return function()\n"
     "  local m, r = q:fuse { distance = 0.01 }\n"
     "  local m2 = g:fuse {}\n"
     "  return m:hash() .. S.hash(r) .. m2:hash()\n"
     "end"},
    {"mesh:keep_sourced", NULL,
     "local g = S.grid { size = { 6, 6 }, cells = { 3, 3 } }\n"
     "local solid = g:extrude { depth = 2 }\n"
     "local low = S.grid { size = { 6, 6 }, cells = { 2, 2 }, center = { 0, -2, 0 } }\n"
     "return function()\n"
     "  local k, r = solid:keep_sourced({ { 'terrain', g } }, { tolerance = 0.5 })\n"
     "  local k2 = solid:keep_sourced { top = g, bottom = { low } }\n"
     "  return k:hash() .. S.hash(r) .. k2:hash()\n"
     "end"},
    {"mesh:displace + S.noise.sample", NULL,
     "local g = S.grid { size = { 6, 6 }, cells = { 4, 4 } }\n"
     "return function()\n"
     "  local layers = { { noise = { type = 'perlin', frequency = 0.3 }, amplitude = 1 },\n"
     "                   { noise = { type = 'worley', frequency = 0.5, warp = { noise = { type = 'simplex' }, amplitude = 0.5 } },\n"
     "                     amplitude = 0.5, invert = true } }\n"
     "  local m, st = g:displace { mask = g:attr('uv'):component(1), layers = layers }\n"
     "  local m2 = g:displace { along = { 0, 1, 0 }, layers = { layers[1] } }\n"
     "  local n = S.noise.sample({ type = 'veins', frequency = 0.2 }, g)\n"
     "  return m:hash() .. S.hash(st) .. m2:hash() .. S.hash(n)\n"
     "end"},
    {"S.stamp + curve:project", NULL,
     "local t = S.grid { size = { 20, 20 }, cells = { 8, 8 } }\n"
     "local target = S.grid { size = { 6, 6 }, cells = { 3, 3 }, center = { 0, 2, 0 } }\n"
     "local c = S.curve { {-5,5,0}, {0,5,1}, {5,5,0} }\n"
     "return function()\n"
     "  local m, r = S.stamp(t, target, { blend = 2 })\n"
     "  local m2 = S.stamp(t, { target }, { mode = 'up' })\n"
     "  return m:hash() .. S.hash(r) .. m2:hash() .. c:project(t, { offset = 1 }):hash()\n"
     "end"},
    {"geometry:distance_to", NULL,
     "local t = S.grid { size = { 20, 20 }, cells = { 8, 8 } }\n"
     "local target = S.grid { size = { 6, 6 }, cells = { 3, 3 }, center = { 0, 2, 0 } }\n"
     "return function()\n"
     "  return t:distance_to(target, { blend = 3 }):hash() .. t:distance_to(target, { blend = 3, mode = '3d', name = 'm3' }):hash()\n"
     "end"},
    /* one volume operation per snippet, on volumes made in the setup: a
     * volume operation costs milliseconds even on a small grid, and a run that
     * fails in a later operation pays for the earlier ones */
    {"S.volume.from_mesh", NULL,
     "local b = S.box { size = 2 }\n"
     "local v = S.volume.from_mesh(b, { voxel = 0.5 })\n"
     "local w = S.volume.from_mesh(S.sphere { radius = 1, center = { 0.5, 0.5, 0.5 }, segments = 3 }, { voxel = 0.5 })\n"
     "return function() return S.volume.from_mesh(b, { voxel = 0.5 }):hash() end"},
    {"volume:to_mesh", NULL,
     "local b = S.box { size = 2 }\n"
     "local v = S.volume.from_mesh(b, { voxel = 0.5 })\n"
     "local w = S.volume.from_mesh(S.sphere { radius = 1, center = { 0.5, 0.5, 0.5 }, segments = 3 }, { voxel = 0.5 })\n"
     "return function() return v:to_mesh {}:hash() end"},
    {"volume:union / subtract", NULL,
     "local b = S.box { size = 2 }\n"
     "local v = S.volume.from_mesh(b, { voxel = 0.5 })\n"
     "local w = S.volume.from_mesh(S.sphere { radius = 1, center = { 0.5, 0.5, 0.5 }, segments = 3 }, { voxel = 0.5 })\n"
     "return function() return v:union(w):hash() .. v:subtract(w):hash() end"},
    {"volume:offset", NULL,
     "local b = S.box { size = 2 }\n"
     "local v = S.volume.from_mesh(b, { voxel = 0.5 })\n"
     "local w = S.volume.from_mesh(S.sphere { radius = 1, center = { 0.5, 0.5, 0.5 }, segments = 3 }, { voxel = 0.5 })\n"
     "return function() return v:offset(0.25):hash() end"},
    {"volume:smooth", NULL,
     "local b = S.box { size = 2 }\n"
     "local v = S.volume.from_mesh(b, { voxel = 0.5 })\n"
     "local w = S.volume.from_mesh(S.sphere { radius = 1, center = { 0.5, 0.5, 0.5 }, segments = 3 }, { voxel = 0.5 })\n"
     "return function() return v:smooth {}:hash() end"},
    {"volume:noise", NULL,
     "local b = S.box { size = 2 }\n"
     "local v = S.volume.from_mesh(b, { voxel = 0.5 })\n"
     "local w = S.volume.from_mesh(S.sphere { radius = 1, center = { 0.5, 0.5, 0.5 }, segments = 3 }, { voxel = 0.5 })\n"
     "return function() return v:noise { amplitude = 0.2, frequency = 0.5, octaves = 1 }:hash() end"},
    {"S.volume.estimate", NULL,
     "local b = S.box { size = 2 }\n"
     "local v = S.volume.from_mesh(b, { voxel = 0.5 })\n"
     "local w = S.volume.from_mesh(S.sphere { radius = 1, center = { 0.5, 0.5, 0.5 }, segments = 3 }, { voxel = 0.5 })\n"
     "return function() return S.hash(S.volume.estimate(b, { voxel = 0.5 })) end"},
    {"S.volume.load + volume:save", NULL,
     "local v = S.volume.from_mesh(S.box { size = 2 }, { voxel = 0.5 })\n"
     "v:save(VDB_PATH)\n"
     "return function()\n"
     "  v:save(SAVE_DIR .. '/v.vdb')\n"
     "  return S.volume.load(VDB_PATH):hash()\n"
     "end"},
    {"S.load (obj, ply, glb)", NULL,
     "local b = S.box { divisions = 1 }\n"
     "b:save(OBJ_PATH); b:save(PLY_PATH); b:save(GLB_PATH)\n"
     "return function()\n"
     "  return S.load(OBJ_PATH):hash() .. S.load(PLY_PATH):hash() .. S.load(GLB_PATH):hash()\n"
     "end"},
    {"geometry:save (obj, ply, glb)", NULL,
     "local b = S.box { divisions = 1 } -- PLY cannot store its vertex uv: the warning's path too\n"
     "return function()\n"
     "  b:save(SAVE_DIR .. '/b.obj'); b:save(SAVE_DIR .. '/b.ply', { ascii = true }); b:save(SAVE_DIR .. '/b.glb')\n"
     "  return 'saved'\n"
     "end"},
    {"S.hash + geometry:hash + volume:hash", NULL,
     "local g = S.grid { size = { 4, 4 }, cells = { 4, 4 } }\n"
     "return function() return S.hash { g, g:attr 'P', { 1, 2, x = 'y' } } .. g:hash() end"},
    {"core._retain (what a preview keeps)", "require 'strata.core'._retain ~= nil",
     "local core = require 'strata.core'\n"
     "local g = S.grid { size = { 4, 4 }, cells = { 4, 4 } }\n"
     "return function() return core._retain(g):hash() end"},
    {"geometry:transform", "S.box {}.transform ~= nil",
     "local b = S.box { divisions = 1 }\n"
     "local c = S.curve { {0,0,0}, {1,0,0}, {2,1,0} }\n"
     "local p = S.points { {0,0,0}, {1,2,3} }\n"
     "return function()\n"
     "  return b:transform { translate = { 1, 2, 3 }, rotate = { 0, 45, 0 }, scale = { 2, 1, -1 } }:hash()\n"
     "    .. c:transform { rotate = { 90, 0, 0 } }:hash() .. p:transform { scale = 2, order = 'trs' }:hash()\n"
     "end"},
    {"mesh:select / delete / group_mask", "S.box {}.select ~= nil and S.box {}.delete ~= nil and S.box {}.group_mask ~= nil",
     "local solid = S.grid { size = { 6, 6 }, cells = { 3, 3 } }:extrude { depth = 2 }\n"
     "return function()\n"
     "  local mask = solid:group_mask('top')\n"
     "  return solid:select { group = 'top' }:hash() .. solid:delete { group = { 'walls', 'bottom' } }:hash()\n"
     "    .. solid:select { where = mask, points = 'any' }:hash() .. S.hash(mask)\n"
     "end"},
    {"curve:slice", "S.curve { {0,0,0}, {1,0,0} }.slice ~= nil",
     "local c = S.curve { {0,0,0}, {1,0,0}, {2,0,0}, {3,0,1}, {4,0,1} }\n"
     "local loop = S.curve { {0,0,0}, {4,0,0}, {4,0,4}, {0,0,4}, closed = true }\n"
     "return function()\n"
     "  return c:slice { from = 2, to = 4 }:hash() .. c:slice { from = 0.5, to = 2.5, by = 'length' }:hash()\n"
     "    .. loop:slice { from = 3, to = 1 }:hash()\n"
     "end"},
};
static const snippet *snippets = SNIPPETS;
static size_t nsnippets = sizeof SNIPPETS / sizeof SNIPPETS[0];

/* ---- where we are, for a crash report ---- */
static volatile const char *cur_snippet = "(setup)";
static volatile const char *cur_mode = "-";
static volatile long cur_n = 0;

static void say_where(void) {
    char buf[512];
    int len = strcmp((const char *)cur_mode, "-") == 0
                  ? snprintf(buf, sizeof buf, "\ntest_lua_oom: died in %s\n", (const char *)cur_snippet)
                  : snprintf(buf, sizeof buf, "\ntest_lua_oom: died in snippet '%s', %s, n = %ld\n",
                             (const char *)cur_snippet, (const char *)cur_mode, (long)cur_n);
    if (len > 0) { ssize_t w = write(2, buf, (size_t)len); (void)w; }
}

#if !UNDER_ASAN
static void on_crash(int sig) {
    say_where();
    signal(sig, SIG_DFL);
    raise(sig);
}
#endif

/* ---- the Lua state, as the host makes it ---- */
/* In a single-failure run, the one failing allocation may be one of Lua's own:
 * Lua would collect and retry it, succeed, and run the whole operation again
 * for nothing that concerns the bindings (a volume operation takes up to a
 * tenth of a second).
 * So once Lua has seen its failure, every later Lua allocation fails too (a
 * memory error soon after, as in the sticky sweep) while the runtime's
 * allocations go on succeeding. lua_failed also tells which kind the failing
 * allocation was. */
static struct {
    int single;     /* a single-failure run is armed */
    int lua_failed; /* ... and the failing allocation was Lua's */
} heap;

static void *oom_alloc(void *ud, void *ptr, size_t osize, size_t nsize) {
    (void)ud;
    size_t old = ptr ? osize : 0;
    if (nsize == 0) {
        strata_free(ptr);
        return NULL;
    }
    if (heap.lua_failed && nsize > old) return NULL;
    void *p = strata_realloc(ptr, nsize);
    if (!p && heap.single) heap.lua_failed = 1;
    if (!p && nsize <= old) return ptr; /* Lua requires that shrinking never fails */
    return p;
}

static int warnings; /* Lua warnings: an error in a __gc metamethod shows up here */
static char warning[1024];
static void on_warn(void *ud, const char *msg, int tocont) {
    (void)ud;
    size_t len = strlen(warning);
    if (len == 0 && msg[0] == '@' && !tocont) return; /* a control message */
    snprintf(warning + len, sizeof warning - len, "%s", msg);
    if (tocont) return;
    warnings++;
    fprintf(stderr, "test_lua_oom: Lua warning in '%s' (%s, n = %ld): %s\n", (const char *)cur_snippet,
            (const char *)cur_mode, (long)cur_n, warning);
    warning[0] = '\0';
}

typedef struct paths {
    const char *hm, *obj, *ply, *glb, *vdb, *save_dir;
} paths;

static int setup_state(lua_State *L) {
    const paths *p = lua_touserdata(L, 2);
    luaL_openlibs(L);
    strata_lua_text_only(L);
    strata_lua_set_ctx(L, lua_touserdata(L, 1));
    strata_lua_preload(L);
    lua_createtable(L, 0, 1); /* registry["strata.run"]: no recipe, quiet */
    lua_pushboolean(L, 1);
    lua_setfield(L, -2, "quiet");
    lua_setfield(L, LUA_REGISTRYINDEX, "strata.run");
    lua_getglobal(L, "require");
    lua_pushliteral(L, "strata");
    lua_call(L, 1, 1);
    lua_setglobal(L, "S");
    lua_pushstring(L, p->hm); lua_setglobal(L, "HM_PATH");
    lua_pushstring(L, p->obj); lua_setglobal(L, "OBJ_PATH");
    lua_pushstring(L, p->ply); lua_setglobal(L, "PLY_PATH");
    lua_pushstring(L, p->glb); lua_setglobal(L, "GLB_PATH");
    lua_pushstring(L, p->vdb); lua_setglobal(L, "VDB_PATH");
    lua_pushstring(L, p->save_dir); lua_setglobal(L, "SAVE_DIR");
    return 0;
}

static lua_State *new_state(strata_context *ctx, const paths *p) {
    lua_State *L = lua_newstate(oom_alloc, NULL);
    if (!L) return NULL;
    lua_setwarnf(L, on_warn, NULL);
    lua_pushcfunction(L, setup_state);
    lua_pushlightuserdata(L, ctx);
    lua_pushlightuserdata(L, (void *)p);
    if (lua_pcall(L, 2, 0, 0) != LUA_OK) {
        fprintf(stderr, "test_lua_oom: cannot set up the Lua state: %s\n", lua_tostring(L, -1));
        lua_close(L);
        return NULL;
    }
    return L;
}

/* Runs the setup of s; leaves the operation on the stack and returns 1, or
 * returns 0 (skipped: *why says why) or -1 (an error: printed). */
static int load_snippet(lua_State *L, const snippet *s, char *why, size_t whylen) {
    if (s->needs) {
        char code[512];
        snprintf(code, sizeof code, "return %s", s->needs);
        int ok = luaL_loadbufferx(L, code, strlen(code), "=needs", "t") == LUA_OK && lua_pcall(L, 0, 1, 0) == LUA_OK &&
                 lua_toboolean(L, -1);
        if (!ok) {
            snprintf(why, whylen, "%s: %s", s->needs, lua_type(L, -1) == LUA_TSTRING ? lua_tostring(L, -1) : "false");
            lua_pop(L, 1);
            return 0;
        }
        lua_pop(L, 1);
    }
    char chunk[128];
    snprintf(chunk, sizeof chunk, "=%s", s->name);
    if (luaL_loadbufferx(L, s->code, strlen(s->code), chunk, "t") != LUA_OK || lua_pcall(L, 0, 1, 0) != LUA_OK) {
        fprintf(stderr, "test_lua_oom: '%s': setup failed: %s\n", s->name, lua_tostring(L, -1));
        lua_pop(L, 1);
        return -1;
    }
    if (!lua_isfunction(L, -1)) {
        fprintf(stderr, "test_lua_oom: '%s': setup did not return a function\n", s->name);
        lua_pop(L, 1);
        return -1;
    }
    return 1;
}

/* The operation at idx, called under pcall with the failure switch set by
 * arm(n). Returns the pcall status; the result or the error is on the stack. */
static int run_op(lua_State *L, int idx, void (*arm)(long), long n, int *lua_failed) {
    lua_gc(L, LUA_GCCOLLECT);
    lua_pushvalue(L, idx);
    heap.single = arm == strata_alloc_fail_after;
    heap.lua_failed = 0;
    if (arm) arm(n);
    int rc = lua_pcall(L, 0, 1, 0);
    strata_alloc_fail_after(0);
    if (lua_failed) *lua_failed = heap.lua_failed;
    heap.single = heap.lua_failed = 0;
    return rc;
}

static size_t heap_in_use(void) {
    struct mallinfo2 mi = mallinfo2();
    return mi.uordblks;
}

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static long next_n(long n) { return n < DENSE_UNTIL ? n + 1 : n + 1 + n / 32; }

typedef struct sweep_result {
    long runs, failed, bad_msg, bad_result;
    long core;      /* single: runs whose failing allocation was the runtime's (not Lua's) */
    long core_ok;   /* ... of which succeeded anyway (with the right result) */
    long count;     /* sticky: the operation's allocation count (first n that succeeded, minus 1); -1 if never */
} sweep_result;

/* Knobs for reproducing one finding (the defaults sweep everything):
 * STRATA_OOM_ONLY=text     only the snippets whose name contains text
 * STRATA_OOM_MODE=sticky   only the sticky sweep (or single: only the single one)
 * STRATA_OOM_FROM=n, STRATA_OOM_TO=n   only these n
 * STRATA_OOM_REPEAT=k      sweep each snippet k times (a leak grows the heap every time)
 * STRATA_OOM_VERBOSE=1     print the error of every run whose failing allocation was the runtime's
 * STRATA_OOM_CODE=chunk    sweep this snippet instead of the list (setup; returns the operation) */
static int verbose;
static long n_from = 1, n_to = -1;
static const char *only_mode;

static int says_memory(const char *m) { return m && (strstr(m, "memory") || strstr(m, "Memory")); }

/* One sweep of the operation at stack index op_idx. */
static void sweep(lua_State *L, const snippet *s, int op_idx, const char *want, int sticky, long last,
                  sweep_result *r) {
    memset(r, 0, sizeof *r);
    r->count = -1;
    cur_mode = sticky ? "sticky sweep (fail_from)" : "single sweep (fail_after)";
    int shown = 0;
    for (long n = 1; n <= last; n = next_n(n)) {
        if (n < n_from) continue;
        if (n_to > 0 && n > n_to) break;
        cur_n = n;
        int lua_failed = 0;
        int rc = run_op(L, op_idx, sticky ? strata_alloc_fail_from : strata_alloc_fail_after, n, &lua_failed);
        int core = !sticky && !lua_failed;
        r->runs++;
        r->core += core;
        if (rc == LUA_OK) {
            const char *got = lua_tostring(L, -1);
            if (!got || strcmp(got, want) != 0) {
                r->bad_result++;
                if (shown++ < 3)
                    fprintf(stderr, "test_lua_oom: '%s' %s n = %ld: succeeded with a different result (%s, want %s)\n",
                            s->name, (const char *)cur_mode, n, got ? got : "(not a string)", want);
            }
            lua_pop(L, 1);
            if (sticky) {
                r->count = n - 1;
                break;
            }
            r->core_ok += core;
        } else {
            r->failed++;
            const char *msg = lua_type(L, -1) == LUA_TSTRING ? lua_tostring(L, -1) : NULL;
            if (!says_memory(msg)) {
                r->bad_msg++;
                if (shown++ < 3)
                    fprintf(stderr, "test_lua_oom: '%s' %s n = %ld: error without \"memory\": %s\n", s->name,
                            (const char *)cur_mode, n, msg ? msg : luaL_typename(L, -1));
            } else if (verbose && core) {
                fprintf(stderr, "  '%s' n = %ld: %s\n", s->name, n, msg);
            }
            lua_pop(L, 1);
        }
        lua_gc(L, LUA_GCCOLLECT);
    }
}

static int write_png(strata_context *ctx, const char *path) {
    unsigned char rgb[8 * 6 * 3];
    for (int i = 0; i < 8 * 6; i++) rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = (unsigned char)(i * 5);
    return strata_png_write_rgb8(ctx, path, 8, 6, rgb) == STRATA_OK;
}

static void quiet_warn(void *user, const char *message) { (void)user; (void)message; }

#if !UNDER_ASAN
/* Whether glibc's per-thread cache keeps a freed chunk counted as in use. */
static int tcache_on(void) {
    void *(*volatile alloc)(size_t) = malloc; /* volatile: the pair must not be optimised away */
    void (*volatile release)(void *) = free;
    size_t before = heap_in_use();
    void *p = alloc(40);
    release(p);
    return heap_in_use() > before;
}
#endif

typedef struct snippet_result {
    int status;               /* 1 swept, 0 skipped, -1 broken (setup or warm-up failed) */
    char why[600];            /* skipped: why */
    sweep_result st, sg;      /* the sticky and the single sweep */
    long long leaked;         /* heap after lua_close minus heap before the state was made */
    double one_run, seconds;  /* the warm-up run's time, the whole snippet's */
} snippet_result;

/* One snippet in a fresh state: setup, warm-up, both sweeps, close. */
static void sweep_snippet(strata_context *ctx, const paths *p, const snippet *s, snippet_result *r) {
    memset(r, 0, sizeof *r);
    r->status = -1;
    cur_snippet = s->name;
    cur_mode = "setup";
    cur_n = 0;
    double ts = now();
    fflush(stdout);
    fflush(stderr);
    size_t before = heap_in_use();
    lua_State *L = new_state(ctx, p);
    if (!L) return;
    int ld = load_snippet(L, s, r->why, sizeof r->why);
    if (ld != 1) {
        r->status = ld;
        lua_close(L);
        return;
    }
    int op = lua_gettop(L);
    /* warm-up: the result every succeeding run must give */
    cur_mode = "warm-up";
    double tw = now();
    int rc = run_op(L, op, NULL, 0, NULL);
    r->one_run = now() - tw;
    if (rc != LUA_OK || !lua_isstring(L, -1)) {
        fprintf(stderr, "test_lua_oom: '%s' fails without failures: %s\n", s->name,
                lua_isstring(L, -1) ? lua_tostring(L, -1) : luaL_typename(L, -1));
        lua_close(L);
        return;
    }
    char want[2048];
    snprintf(want, sizeof want, "%s", lua_tostring(L, -1));
    lua_pop(L, 1);
    if (!only_mode || strcmp(only_mode, "single") != 0) sweep(L, s, op, want, 1, MAX_N, &r->st);
    else r->st.count = n_to > 0 ? n_to : MAX_N; /* single only: give STRATA_OOM_TO */
    long last = r->st.count >= 0 ? r->st.count : MAX_N;
    if (!only_mode || strcmp(only_mode, "sticky") != 0) sweep(L, s, op, want, 0, last, &r->sg);
    cur_mode = "close";
    cur_n = 0;
    lua_settop(L, 0);
    lua_close(L);
    r->leaked = (long long)heap_in_use() - (long long)before;
    r->seconds = now() - ts;
    r->status = 1;
}

int main(int argc, char **argv) {
    (void)argc;
#if !UNDER_ASAN
    size_t tolerance = LEAK_TOLERANCE_CACHED;
    if (tcache_on() && !getenv("STRATA_OOM_REEXEC")) { /* again, with the caches off (see LEAK_TOLERANCE_EXACT) */
        const char *tun = getenv("GLIBC_TUNABLES");
        char buf[4096];
        snprintf(buf, sizeof buf, "%s%sglibc.malloc.tcache_count=0:glibc.malloc.arena_max=1", tun ? tun : "",
                 tun && *tun ? ":" : "");
        setenv("GLIBC_TUNABLES", buf, 1);
        setenv("STRATA_OOM_REEXEC", "1", 1);
        fflush(stdout);
        execv("/proc/self/exe", argv);
        perror("test_lua_oom: cannot run again with glibc's tcache off");
    }
    if (!tcache_on()) tolerance = LEAK_TOLERANCE_EXACT;
    fprintf(stdout, "heap check: glibc's tcache %s, tolerance %zu bytes\n", tolerance ? "on" : "off", tolerance);
#endif
#if UNDER_ASAN
    __sanitizer_set_death_callback(say_where);
#else
    signal(SIGSEGV, on_crash);
    signal(SIGBUS, on_crash);
    signal(SIGABRT, on_crash);
    signal(SIGFPE, on_crash);
    signal(SIGILL, on_crash);
#endif
    const char *only = getenv("STRATA_OOM_ONLY");
    const char *rep = getenv("STRATA_OOM_REPEAT");
    verbose = getenv("STRATA_OOM_VERBOSE") != NULL;
    only_mode = getenv("STRATA_OOM_MODE");
    if (getenv("STRATA_OOM_FROM")) n_from = atol(getenv("STRATA_OOM_FROM"));
    if (getenv("STRATA_OOM_TO")) n_to = atol(getenv("STRATA_OOM_TO"));
    int knobs = only_mode || n_from > 1 || n_to > 0;
    int repeat = rep && atoi(rep) > 0 ? atoi(rep) : 1;
    snippet custom = {"STRATA_OOM_CODE", NULL, getenv("STRATA_OOM_CODE")};
    if (custom.code) snippets = &custom, nsnippets = 1;
    double t0 = now();
    strata_context *ctx = strata_context_new();
    CHECK(ctx != NULL);
    if (!ctx) return test_finish();
    CHECK_OK(ctx, strata_context_set_threads(ctx, 1));
    strata_context_set_warn(ctx, quiet_warn, NULL); /* stamp and friends warn by design */
    strata_context_set_note(ctx, quiet_warn, NULL);

    char hm[4200], obj[4200], ply[4200], glb[4200], vdb[4200], save_dir[4200];
    snprintf(hm, sizeof hm, "%s", test_path("oom-hm.png"));
    snprintf(obj, sizeof obj, "%s", test_path("oom-in.obj"));
    snprintf(ply, sizeof ply, "%s", test_path("oom-in.ply"));
    snprintf(glb, sizeof glb, "%s", test_path("oom-in.glb"));
    snprintf(vdb, sizeof vdb, "%s", test_path("oom-in.vdb"));
    snprintf(save_dir, sizeof save_dir, "%s", test_path("oom-save"));
    /* test_path's folder exists; the save folder is the same folder */
    char *slash = strrchr(save_dir, '/');
    if (slash) *slash = '\0';
    paths p = {hm, obj, ply, glb, vdb, save_dir};
    CHECK(write_png(ctx, hm));

    /* warm-up of the whole process: every snippet once, in a state closed
     * before the first heap measurement */
    {
        lua_State *L = new_state(ctx, &p);
        CHECK(L != NULL);
        if (!L) return test_finish();
        for (size_t i = 0; i < nsnippets; i++) {
            char why[600];
            if (only && !strstr(snippets[i].name, only)) continue;
            cur_snippet = snippets[i].name;
            if (load_snippet(L, &snippets[i], why, sizeof why) != 1) continue;
            if (lua_pcall(L, 0, 1, 0) != LUA_OK)
                fprintf(stderr, "test_lua_oom: '%s' fails without failures: %s\n", snippets[i].name, lua_tostring(L, -1));
            lua_pop(L, 1);
        }
        lua_close(L);
    }

    long total_runs = 0;
    int covered = 0, skipped = 0, leaking = 0;
    for (size_t i = 0; i < nsnippets; i++)
        for (int pass = 0; pass < repeat; pass++) {
            const snippet *s = &snippets[i];
            if (only && !strstr(s->name, only)) continue;
            snippet_result r;
            sweep_snippet(ctx, &p, s, &r);
            if (r.status == 0) {
                fprintf(stdout, "%s: skipped (%s)\n", s->name, r.why);
                skipped += pass == 0;
                continue;
            }
            CHECK(r.status == 1);
            if (r.status != 1) continue;
            covered += pass == 0;
            total_runs += r.st.runs + r.sg.runs;
            char heap[64] = "heap: LeakSanitizer at exit";
#if !UNDER_ASAN
            snprintf(heap, sizeof heap, "heap %+lld B", r.leaked);
#endif
            fprintf(stdout, "%s\n    %ld allocations (%ld the runtime's, %ld of them survived); %ld + %ld runs; "
                            "%s; one run %.1f ms, all %.2f s\n",
                    s->name, r.st.count, r.sg.core, r.sg.core_ok, r.st.runs, r.sg.runs, heap, 1e3 * r.one_run,
                    r.seconds);
            CHECK(knobs || r.st.count >= 0); /* the sweep reached the end */
            CHECK(r.st.bad_msg == 0 && r.sg.bad_msg == 0);
            CHECK(r.st.bad_result == 0 && r.sg.bad_result == 0);
#if !UNDER_ASAN
            /* A leak grows the heap on every sweep; a library's one-time lazy
             * allocation (a TBB worker's first task, say) grows it once, at a
             * moment that depends on timing. So a snippet that grew the heap is
             * swept twice more, and it leaks when all three sweeps grew it. */
            if (r.leaked > (long long)tolerance) {
                long long again[2];
                int grew = 1;
                for (int k = 0; k < 2; k++) {
                    snippet_result c;
                    sweep_snippet(ctx, &p, s, &c);
                    again[k] = c.leaked;
                    grew += c.status == 1 && c.leaked > (long long)tolerance;
                }
                fprintf(grew == 3 ? stderr : stdout,
                        "test_lua_oom: '%s': the heap grew by %lld, %lld and %lld bytes in three sweeps (tolerance %zu)%s\n",
                        s->name, r.leaked, again[0], again[1], tolerance,
                        grew == 3 ? ": a leak" : ": not every time, so not a leak");
                leaking += grew == 3;
                CHECK(grew < 3);
            }
#endif
        }
    cur_snippet = "the end of main";
    cur_mode = "-";
    CHECK(warnings == 0);
    fprintf(stdout, "%d snippets swept, %d skipped, %d leaking, %ld runs under allocation failures, no crash; %.1f s\n",
            covered, skipped, leaking, total_runs, now() - t0);
    strata_context_release(ctx);
    int rc = test_finish();
    cur_snippet = "(LeakSanitizer's check at exit: the leaks of the whole run)";
    fflush(stdout); /* LeakSanitizer ends the process without flushing stdio */
    fflush(stderr);
    return rc;
}
