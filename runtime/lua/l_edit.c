/* Lua bindings for editing geometry: transform, curve slices, face selection
 * and group masks (declared in lua/strata/ops_edit.lua). */
#include "lua/lstrata.h"

void strata_lua_open_edit(lua_State *L) {
    static const luaL_Reg fns[] = {{NULL, NULL}};
    strata_lua_register(L, fns);
}
