/* `strata help`, `strata stubs`, `strata doc`: the registry's subcommands
 * (lua/strata/tools.lua). A plain Lua state with the embedded library and a
 * context, no recipe, no outputs. */
#include "lua/host.h"
#include "lua/lstrata.h"
#include <lualib.h>
#include <stdio.h>
#include <string.h>

typedef struct tool_args {
    const char *tool;
    int argc;
    const char *const *argv;
    strata_context *ctx;
    int rc;
} tool_args;

static int run_tool(lua_State *L) {
    tool_args *a = lua_touserdata(L, 1);
    luaL_openlibs(L);
    strata_lua_text_only(L);
    strata_lua_set_ctx(L, a->ctx);
    strata_lua_preload(L);
    lua_createtable(L, 0, 2); /* registry["strata.run"]: no recipe, quiet */
    lua_pushboolean(L, 1);
    lua_setfield(L, -2, "quiet");
    lua_setfield(L, LUA_REGISTRYINDEX, "strata.run");
    lua_getglobal(L, "require");
    lua_pushliteral(L, "strata.tools");
    lua_call(L, 1, 1);
    if (lua_getfield(L, -1, a->tool) != LUA_TFUNCTION) return luaL_error(L, "no tool '%s'", a->tool);
    luaL_checkstack(L, a->argc, "too many arguments");
    for (int i = 0; i < a->argc; i++) lua_pushstring(L, a->argv[i]);
    lua_call(L, a->argc, 1);
    a->rc = (int)lua_tointeger(L, -1);
    return 0;
}

int strata_host_tool(const char *tool, int argc, const char *const *argv) {
    tool_args a = {tool, argc, argv, strata_context_new(), 1};
    if (!a.ctx) { fprintf(stderr, "strata: out of memory\n"); return 1; }
    lua_State *L = luaL_newstate();
    if (!L) { strata_context_release(a.ctx); fprintf(stderr, "strata: out of memory\n"); return 1; }
    lua_pushcfunction(L, run_tool);
    lua_pushlightuserdata(L, &a);
    if (lua_pcall(L, 1, 0, 0) != LUA_OK) {
        fprintf(stderr, "strata %s: %s\n", tool, lua_tostring(L, -1) ? lua_tostring(L, -1) : "error");
        a.rc = 1;
    }
    lua_close(L);
    strata_context_release(a.ctx);
    return a.rc;
}
