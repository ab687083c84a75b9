/* What a recipe may load and touch.
 *
 * Always: Lua source only. load, loadfile, dofile and require's file searcher
 * load text chunks ("t" mode), so precompiled or corrupted bytecode, which the
 * Lua VM does not verify and which can crash it, never runs.
 *
 * With --sandbox: the recipe runs in an environment built from an allow-list
 * (the practice of Redis's Lua scripting: no io, no os but the clock, no
 * debug, no package, no string.dump, no C modules, bytecode refused, built-in
 * names read-only), and every file strata opens for the recipe is checked:
 * reads only under the recipe's folder, the paths given on the command line
 * and the run's own outputs; writes only into the run's staging folder.
 * Paths are compared after realpath(), so `..` and symlinks cannot step out.
 */
#define _GNU_SOURCE
#include "lua/lstrata.h"
#include <errno.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char SANDBOX_KEY = 's';
static const char ENV_KEY = 'e';

void strata_lua_set_sandbox(lua_State *L, const strata_sandbox *sb) {
    lua_pushlightuserdata(L, (void *)sb);
    lua_rawsetp(L, LUA_REGISTRYINDEX, &SANDBOX_KEY);
}

static const strata_sandbox *sandbox(lua_State *L) {
    lua_rawgetp(L, LUA_REGISTRYINDEX, &SANDBOX_KEY);
    const strata_sandbox *sb = lua_touserdata(L, -1);
    lua_pop(L, 1);
    return sb && sb->enabled ? sb : NULL;
}


/* root is a realpath; path (a realpath) is root itself or inside it. */
static int inside(const char *path, const char *root) {
    size_t n = strlen(root);
    if (n == 1 && root[0] == '/') return 1;
    return strncmp(path, root, n) == 0 && (path[n] == 0 || path[n] == '/');
}

/* The realpath of path, or of its folder plus its last name when it does not
 * exist yet (a file about to be written). 0 on success. */
static int resolve(const char *path, char out[PATH_MAX]) {
    if (realpath(path, out)) return 0;
    if (errno != ENOENT) return -1;
    char dir[PATH_MAX];
    if (snprintf(dir, sizeof dir, "%s", path) >= (int)sizeof dir) return -1;
    char *slash = strrchr(dir, '/');
    const char *base = slash ? slash + 1 : dir;
    char folder[PATH_MAX];
    if (slash == dir) snprintf(folder, sizeof folder, "/");
    else if (slash) { *slash = 0; snprintf(folder, sizeof folder, "%s", dir); }
    else snprintf(folder, sizeof folder, ".");
    if (!*base || !strcmp(base, ".") || !strcmp(base, "..")) return -1;
    char rf[PATH_MAX];
    if (!realpath(folder, rf)) {
        if (errno != ENOENT) return -1;
        /* a chain of folders about to be made (S.out "a/b/c.obj"): resolve the parent */
        if (resolve(folder, rf)) return -1;
    }
    if (snprintf(out, PATH_MAX, "%s%s%s", rf, strcmp(rf, "/") ? "/" : "", base) >= PATH_MAX) return -1;
    return 0;
}

/* The stage cache tracks what a stage reads and writes: while it runs,
 * registry[key] is a list the paths are appended to (lua/strata/cache.lua). */
static void append(lua_State *L, const char *key, const char *path) {
    if (lua_getfield(L, LUA_REGISTRYINDEX, key) == LUA_TTABLE) {
        lua_pushstring(L, path);
        lua_rawseti(L, -2, (lua_Integer)lua_rawlen(L, -2) + 1);
    }
    lua_pop(L, 1);
}
/* `strata watch` re-runs when any file the run read changes: every read, and
 * every Lua part required, goes on registry["strata.reads_all"] too. */
static void track(lua_State *L, const char *key, const char *path) {
    append(L, key, path);
    if (strcmp(key, "strata.writes") != 0) append(L, "strata.reads_all", path);
}

void strata_lua_check_read(lua_State *L, const char *what, const char *path) {
    track(L, "strata.reads", path);
    const strata_sandbox *sb = sandbox(L);
    if (!sb) return;
    char real[PATH_MAX];
    /* a missing file is judged by where it would be, so the answer never
     * tells whether something exists outside */
    if (resolve(path, real) == 0) {
        if (sb->recipe_dir && inside(real, sb->recipe_dir)) return;
        if (sb->write_root && inside(real, sb->write_root)) return;
        if (sb->out_dir && inside(real, sb->out_dir)) return;
        for (int i = 0; i < sb->nread; i++)
            if (inside(real, sb->read_roots[i])) return;
    }
    strata_lua_error(L, "%s: sandbox: reading '%s' is not allowed (a sandboxed recipe reads only under its own "
                     "folder, the paths given on the command line (--allow-read) and its outputs)", what, path);
}

void strata_lua_check_write(lua_State *L, const char *what, const char *path) {
    track(L, "strata.writes", path);
    const strata_sandbox *sb = sandbox(L);
    if (!sb) return;
    char real[PATH_MAX];
    struct stat st;
    /* a symlink planted in the outputs must not redirect a write */
    if (lstat(path, &st) == 0 && S_ISLNK(st.st_mode)) real[0] = 0;
    else if (resolve(path, real)) real[0] = 0;
    if (real[0] && sb->write_root && inside(real, sb->write_root)) return;
    strata_lua_error(L, "%s: sandbox: writing '%s' is not allowed (a sandboxed recipe writes only its outputs, "
                     "at paths from S.out)", what, path);
}

/* ---- text-only loading ---- */

/* load(chunk [, chunkname [, mode [, env]]]): as Lua's, but text chunks only,
 * and in the sandbox a chunk without env gets the recipe's environment (not the
 * host's globals). Upvalue 1: Lua's own load. */
static int safe_load(lua_State *L) {
    int n = lua_gettop(L);
    const char *mode = luaL_optstring(L, 3, "bt");
    lua_settop(L, 4); /* the arguments stay at 1..4 while the call is built */
    if (lua_type(L, 1) == LUA_TSTRING) {
        size_t len;
        const char *s = lua_tolstring(L, 1, &len);
        if (len > 0 && s[0] == LUA_SIGNATURE[0]) {
            luaL_pushfail(L);
            lua_pushliteral(L, "load: binary chunks are refused (strata runs Lua source only)");
            return 2;
        }
    }
    if (!strchr(mode, 't')) {
        luaL_pushfail(L);
        lua_pushfstring(L, "load: mode '%s' is refused (strata runs Lua source only; use mode 't')", mode);
        return 2;
    }
    lua_pushvalue(L, lua_upvalueindex(1));
    lua_pushvalue(L, 1);
    lua_pushvalue(L, 2);
    lua_pushliteral(L, "t");
    int nargs = 3;
    if (n >= 4) { lua_pushvalue(L, 4); nargs = 4; }
    else if (sandbox(L)) { lua_rawgetp(L, LUA_REGISTRYINDEX, &ENV_KEY); nargs = 4; }
    lua_call(L, nargs, LUA_MULTRET);
    return lua_gettop(L) - 4;
}

/* Loads a file as text, with the sandbox's checks and environment. Pushes the
 * chunk, or fail and a message. */
static int load_file_text(lua_State *L, const char *what, const char *path, int env_idx) {
    if (path) track(L, "strata.reads", path); /* loadfile, dofile: the stage cache's inputs */
    const strata_sandbox *sb = sandbox(L);
    if (sb) {
        if (!path) strata_lua_error(L, "%s: sandbox: reading standard input is not allowed", what);
        char real[PATH_MAX];
        if (!realpath(path, real) || !sb->recipe_dir || !inside(real, sb->recipe_dir))
            strata_lua_error(L, "%s: sandbox: '%s' is not a Lua file under the recipe's folder", what, path);
    }
    if (luaL_loadfilex(L, path, "t") != LUA_OK) {
        luaL_pushfail(L);
        lua_insert(L, -2);
        return 2;
    }
    if (env_idx || sb) {
        if (env_idx) lua_pushvalue(L, env_idx);
        else lua_rawgetp(L, LUA_REGISTRYINDEX, &ENV_KEY);
        if (!lua_setupvalue(L, -2, 1)) lua_pop(L, 1);
    }
    return 1;
}

static int safe_loadfile(lua_State *L) {
    const char *path = luaL_optstring(L, 1, NULL);
    const char *mode = luaL_optstring(L, 2, "bt");
    if (!strchr(mode, 't')) {
        luaL_pushfail(L);
        lua_pushfstring(L, "loadfile: mode '%s' is refused (strata runs Lua source only)", mode);
        return 2;
    }
    return load_file_text(L, "loadfile", path, !lua_isnone(L, 3) ? 3 : 0);
}

static int dofile_cont(lua_State *L, int d1, lua_KContext d2) {
    (void)d1; (void)d2;
    return lua_gettop(L) - 1;
}

static int safe_dofile(lua_State *L) {
    const char *path = luaL_optstring(L, 1, NULL);
    lua_settop(L, 1);
    if (load_file_text(L, "dofile", path, 0) != 1) return lua_error(L);
    lua_callk(L, 0, LUA_MULTRET, 0, dofile_cont);
    return dofile_cont(L, 0, 0);
}

/* package.searchers[2] without bytecode: finds name on package.path, loads it as text. */
static int text_searcher(lua_State *L) {
    const char *name = luaL_checkstring(L, 1);
    lua_getglobal(L, "package");
    lua_getfield(L, -1, "searchpath");
    lua_pushstring(L, name);
    lua_getfield(L, -3, "path");
    lua_call(L, 2, 2);
    if (lua_isnil(L, -2)) return 1; /* the "no file" message */
    const char *file = lua_tostring(L, -2);
    track(L, "strata.reads", file); /* a part required inside a stage is one of its inputs */
    if (luaL_loadfilex(L, file, "t") != LUA_OK)
        return luaL_error(L, "error loading module '%s' from file '%s':\n\t%s", name, file, lua_tostring(L, -1));
    lua_pushstring(L, file);
    return 2;
}

void strata_lua_text_only(lua_State *L) {
    lua_getglobal(L, "load");
    lua_pushcclosure(L, safe_load, 1);
    lua_setglobal(L, "load");
    lua_pushcfunction(L, safe_loadfile);
    lua_setglobal(L, "loadfile");
    lua_pushcfunction(L, safe_dofile);
    lua_setglobal(L, "dofile");
    if (lua_getglobal(L, "package") == LUA_TTABLE && lua_getfield(L, -1, "searchers") == LUA_TTABLE) {
        lua_pushcfunction(L, text_searcher);
        lua_rawseti(L, -2, 2);
        /* the C searchers (3 and 4) stay: running with everything means a recipe may load C modules */
    }
    lua_settop(L, lua_gettop(L) - 2);
}

/* ---- the sandbox environment ---- */

static int readonly_newindex(lua_State *L) {
    return strata_lua_error(L, "sandbox: '%s' is a read-only library table", lua_tostring(L, lua_upvalueindex(1)));
}

static int readonly_pairs(lua_State *L) {
    lua_getglobal(L, "next");
    lua_pushvalue(L, lua_upvalueindex(1));
    lua_pushnil(L);
    return 3;
}

/* Pushes a read-only copy of the library table global[name], without the
 * fields in `drop` (NULL-terminated; may be NULL) and with only the fields in
 * `keep` when keep is not NULL. */
static void push_readonly_lib(lua_State *L, const char *name, const char *const *keep, const char *const *drop) {
    lua_newtable(L); /* the proxy */
    lua_newtable(L); /* the copy */
    lua_getglobal(L, name);
    lua_pushnil(L);
    while (lua_next(L, -2)) {
        int take = lua_type(L, -2) == LUA_TSTRING;
        if (take) {
            const char *k = lua_tostring(L, -2);
            if (keep) {
                take = 0;
                for (const char *const *p = keep; *p; p++) if (!strcmp(*p, k)) take = 1;
            }
            if (drop) for (const char *const *p = drop; *p; p++) if (!strcmp(*p, k)) take = 0;
        }
        if (take) {
            lua_pushvalue(L, -2);
            lua_insert(L, -2);
            lua_rawset(L, -5);
        } else lua_pop(L, 1);
    }
    lua_pop(L, 1); /* the global */
    lua_createtable(L, 0, 4);
    lua_pushvalue(L, -2);
    lua_setfield(L, -2, "__index");
    lua_pushstring(L, name);
    lua_pushcclosure(L, readonly_newindex, 1);
    lua_setfield(L, -2, "__newindex");
    lua_pushvalue(L, -2);
    lua_pushcclosure(L, readonly_pairs, 1); /* pairs(string) lists the library */
    lua_setfield(L, -2, "__pairs");
    lua_pushstring(L, "read-only");
    lua_setfield(L, -2, "__metatable");
    lua_setmetatable(L, -3);
    lua_pop(L, 1); /* the copy stays reachable through __index */
}

/* collectgarbage with the options that cannot change how the run behaves. */
static int sandbox_collectgarbage(lua_State *L) {
    const char *opt = luaL_optstring(L, 1, "collect");
    if (strcmp(opt, "collect") && strcmp(opt, "count") && strcmp(opt, "step") && strcmp(opt, "isrunning"))
        return strata_lua_error(L, "collectgarbage: sandbox: option '%s' is not allowed (collect, count, step, isrunning)", opt);
    lua_getglobal(L, "collectgarbage");
    lua_insert(L, 1);
    lua_call(L, lua_gettop(L) - 1, LUA_MULTRET);
    return lua_gettop(L);
}

/* setmetatable refusing __gc: a finalizer runs with hooks off, so an endless
 * loop in one could not be stopped by a signal or the timeout. */
static int sandbox_setmetatable(lua_State *L) {
    if (lua_type(L, 2) == LUA_TTABLE && lua_getfield(L, 2, "__gc") != LUA_TNIL)
        return strata_lua_error(L, "setmetatable: sandbox: __gc finalizers are not allowed (they cannot be interrupted)");
    lua_settop(L, 2);
    lua_getglobal(L, "setmetatable");
    lua_insert(L, 1);
    lua_call(L, 2, 1);
    return 1;
}

/* require in the sandbox: the strata library, or a Lua file under the recipe's
 * folder ("parts.rocks" is parts/rocks.lua), run in the recipe's environment. */
static int sandbox_require(lua_State *L) {
    const char *name = luaL_checkstring(L, 1);
    if (!strcmp(name, "strata") || !strncmp(name, "strata.", 7)) {
        lua_getglobal(L, "require");
        lua_pushvalue(L, 1);
        lua_call(L, 1, 1);
        return 1;
    }
    lua_pushvalue(L, lua_upvalueindex(1)); /* the sandbox's own loaded table */
    if (lua_getfield(L, -1, name) != LUA_TNIL) return 1;
    lua_pop(L, 1);
    for (const char *p = name; *p; p++)
        if (!(*p == '.' || *p == '_' || *p == '-' || (*p >= '0' && *p <= '9') || ((*p | 32) >= 'a' && (*p | 32) <= 'z')))
            return strata_lua_error(L, "require '%s': sandbox: module names are letters, digits, '_', '-' and '.'", name);
    const strata_sandbox *sb = sandbox(L);
    luaL_Buffer b;
    luaL_buffinit(L, &b);
    luaL_addstring(&b, sb && sb->recipe_dir ? sb->recipe_dir : ".");
    luaL_addchar(&b, '/');
    for (const char *p = name; *p; p++) luaL_addchar(&b, *p == '.' ? '/' : *p);
    luaL_addstring(&b, ".lua");
    luaL_pushresult(&b);
    const char *file = lua_tostring(L, -1);
    track(L, "strata.reads", file);
    struct stat st;
    if (stat(file, &st) != 0)
        return strata_lua_error(L, "require '%s': sandbox: no module '%s' under the recipe's folder (only the strata "
                                "library and Lua files beside the recipe can be required)", name, file);
    if (load_file_text(L, "require", file, 0) != 1)
        return strata_lua_error(L, "require '%s': %s", name, lua_tostring(L, -1));
    lua_pushvalue(L, 1);
    lua_pushvalue(L, -3);
    lua_call(L, 2, 1);
    if (lua_isnil(L, -1)) { lua_pop(L, 1); lua_pushboolean(L, 1); }
    lua_pushvalue(L, -1);
    lua_setfield(L, -4, name);
    return 1;
}

static int global_newindex(lua_State *L) {
    /* upvalue 1: the built-ins */
    lua_pushvalue(L, 2);
    if (lua_rawget(L, lua_upvalueindex(1)) != LUA_TNIL)
        return strata_lua_error(L, "sandbox: the global '%s' is a built-in and read-only", lua_tostring(L, 2));
    lua_pop(L, 1);
    lua_rawset(L, 1);
    return 0;
}

static const char *const BASE[] = {"assert", "error", "getmetatable", "ipairs", "next", "pairs", "pcall", "print",
                                   "rawequal", "rawget", "rawlen", "rawset", "select", "tonumber", "tostring", "type",
                                   "xpcall", "_VERSION", "warn", NULL};

void strata_lua_push_sandbox_env(lua_State *L) {
    if (lua_rawgetp(L, LUA_REGISTRYINDEX, &ENV_KEY) == LUA_TTABLE) return; /* made already */
    lua_pop(L, 1);
    lua_newtable(L); /* env */
    int env = lua_gettop(L);
    lua_newtable(L); /* built-ins */
    int bi = lua_gettop(L);
    for (const char *const *p = BASE; *p; p++) {
        lua_getglobal(L, *p);
        lua_setfield(L, bi, *p);
    }
    push_readonly_lib(L, "string", NULL, (const char *const[]){"dump", NULL});
    /* methods on strings ("x"):rep() go through the string metatable: point it
     * at the copy without dump, and hide the metatable itself */
    lua_pushliteral(L, "");
    if (lua_getmetatable(L, -1)) {
        lua_getmetatable(L, -3); /* the proxy's metatable: __index is the copy */
        lua_getfield(L, -1, "__index");
        lua_setfield(L, -3, "__index");
        lua_pop(L, 1);
        lua_pushliteral(L, "protected");
        lua_setfield(L, -2, "__metatable");
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
    lua_setfield(L, bi, "string");
    push_readonly_lib(L, "table", NULL, NULL);
    lua_setfield(L, bi, "table");
    push_readonly_lib(L, "math", NULL, NULL);
    lua_setfield(L, bi, "math");
    push_readonly_lib(L, "utf8", NULL, NULL);
    lua_setfield(L, bi, "utf8");
    push_readonly_lib(L, "coroutine", NULL, NULL);
    lua_setfield(L, bi, "coroutine");
    push_readonly_lib(L, "os", (const char *const[]){"clock", "time", "date", "difftime", NULL}, NULL);
    lua_setfield(L, bi, "os");
    lua_pushcfunction(L, sandbox_collectgarbage);
    lua_setfield(L, bi, "collectgarbage");
    lua_pushcfunction(L, sandbox_setmetatable);
    lua_setfield(L, bi, "setmetatable");
    lua_getglobal(L, "load"); /* the text-only load, which gives chunks this env */
    lua_setfield(L, bi, "load");
    lua_pushcfunction(L, safe_loadfile);
    lua_setfield(L, bi, "loadfile");
    lua_pushcfunction(L, safe_dofile);
    lua_setfield(L, bi, "dofile");
    lua_newtable(L);
    lua_pushcclosure(L, sandbox_require, 1);
    lua_setfield(L, bi, "require");
    lua_pushvalue(L, env);
    lua_setfield(L, bi, "_G");
    /* env: empty, reads fall through to the built-ins, which cannot be replaced */
    lua_createtable(L, 0, 3);
    lua_pushvalue(L, bi);
    lua_setfield(L, -2, "__index");
    lua_pushvalue(L, bi);
    lua_pushcclosure(L, global_newindex, 1);
    lua_setfield(L, -2, "__newindex");
    lua_pushliteral(L, "protected");
    lua_setfield(L, -2, "__metatable");
    lua_setmetatable(L, env);
    lua_pop(L, 1); /* built-ins */
    lua_pushvalue(L, env);
    lua_rawsetp(L, LUA_REGISTRYINDEX, &ENV_KEY);
    /* strata's own metatables: a sandboxed recipe may not reach their __gc */
    static const char *const mts[] = {STRATA_MESH_MT, STRATA_POINTS_MT, STRATA_CURVE_MT, STRATA_VOLUME_MT, STRATA_ARRAY_MT, NULL};
    for (const char *const *m = mts; *m; m++) {
        if (luaL_getmetatable(L, *m) == LUA_TTABLE) {
            lua_createtable(L, 0, 1); /* what getmetatable shows: the type's name only */
            lua_pushstring(L, *m);
            lua_setfield(L, -2, "__name");
            lua_setfield(L, -2, "__metatable");
        }
        lua_pop(L, 1);
    }
}
