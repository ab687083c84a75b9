/* Lua bindings for primitives (box, sphere, torus) and OpenSubdiv subdivision. */
#include "lua/lstrata.h"

void strata_lua_open_detail(lua_State *L) { (void)L; }
