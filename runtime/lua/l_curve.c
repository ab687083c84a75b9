/* Curves, profiles and sweeps (filled in with the layout stage). */
#include "lua/lstrata.h"

void strata_lua_open_curve(lua_State *L) { (void)L; }
