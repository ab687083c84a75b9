/* Surface clean-up after meshing: fuse, keep_sourced (filled in with the volume stage). */
#include "lua/lstrata.h"

void strata_lua_open_surface(lua_State *L) { (void)L; }
