#include "lua/lstrata.h"

void strata_lua_open_tiles(lua_State *L) {
    static const luaL_Reg fns[] = {{NULL, NULL}};
    strata_lua_register(L, fns);
}
