/* Projection, stamping and distances with Embree (filled in with the layout stage). */
#include "lua/lstrata.h"

void strata_lua_open_rays(lua_State *L) { (void)L; }
