/* Lua bindings for the noise library (runtime/geo/noise*.c) and layered,
 * masked displacement. */
#include "lua/lstrata.h"

void strata_lua_open_noise(lua_State *L) { (void)L; }
