cmake_minimum_required(VERSION 3.20)
project(strata VERSION 0.1.0 LANGUAGES C CXX)

# Release by default: tests and benchmarks are meaningless at -O0 on big grids.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# -ffp-contract=off: no fused multiply-add contraction, so results do not
# change with the compiler's choice of instructions (byte-identical outputs).
add_compile_options(-Wall -Wextra -Wno-unused-parameter -ffp-contract=off)

option(STRATA_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
if(STRATA_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(LUA REQUIRED IMPORTED_TARGET lua5.4)
# Debian ships FindOpenVDB.cmake in a multiarch folder, not on the default path.
list(APPEND CMAKE_MODULE_PATH "/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB")
find_package(OpenVDB REQUIRED)
find_package(embree 3 REQUIRED)
find_package(PNG REQUIRED)
find_package(Threads REQUIRED)
find_package(TBB REQUIRED)
# Debian's OpenSubdivConfig.cmake names a static library the package lacks.
find_library(OSD_CPU osdCPU REQUIRED)
find_path(OSD_INCLUDE opensubdiv/far/topologyRefiner.h REQUIRED)
find_package(OpenMesh REQUIRED)

# ---- embedded Lua standard library (lua/strata/*.lua -> package.preload) ----
file(GLOB STRATA_LUA_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/lua/strata/*.lua)
set(STRATA_EMBED_C ${CMAKE_BINARY_DIR}/generated/lua_embedded.c)
add_custom_command(
  OUTPUT ${STRATA_EMBED_C}
  COMMAND ${CMAKE_COMMAND} -DOUT=${STRATA_EMBED_C} -DSRC_DIR=${CMAKE_SOURCE_DIR}/lua
          -P ${CMAKE_SOURCE_DIR}/cmake/embed_lua.cmake
  DEPENDS ${STRATA_LUA_FILES} ${CMAKE_SOURCE_DIR}/cmake/embed_lua.cmake
  COMMENT "Embedding Lua modules")

# ---- the runtime: C11 everywhere, C++17 only in runtime/bridge ----
file(GLOB STRATA_C_SOURCES CONFIGURE_DEPENDS
  runtime/core/*.c runtime/geo/*.c runtime/io/*.c runtime/ray/*.c)
file(GLOB STRATA_BRIDGE_SOURCES CONFIGURE_DEPENDS runtime/bridge/*.cpp)
# runtime/core/pool.cpp: the thread pool (TBB arenas) behind strata_parallel_for
# and the bridges; C++ because TBB is, C ABI in core.h.
add_library(strata_runtime STATIC ${STRATA_C_SOURCES} runtime/core/pool.cpp ${STRATA_BRIDGE_SOURCES})
target_include_directories(strata_runtime PUBLIC runtime)
target_include_directories(strata_runtime PRIVATE ${OSD_INCLUDE})
target_link_libraries(strata_runtime PUBLIC
  OpenVDB::openvdb embree PNG::PNG TBB::tbb ${OSD_CPU} OpenMeshCore OpenMeshTools
  Threads::Threads m)

file(GLOB STRATA_LUA_SOURCES CONFIGURE_DEPENDS runtime/lua/*.c)
add_library(strata_lua STATIC ${STRATA_LUA_SOURCES} ${STRATA_EMBED_C})
target_include_directories(strata_lua PUBLIC runtime)
target_link_libraries(strata_lua PUBLIC strata_runtime PkgConfig::LUA)

add_executable(strata runtime/cli/main.c)
target_link_libraries(strata PRIVATE strata_lua)
set_target_properties(strata PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# ---- LuaCATS stubs for lua-language-server, written by the binary from the
# operation registry (`strata stubs DIR`), so they never drift from the code ----
set(STRATA_STUBS ${CMAKE_BINARY_DIR}/stubs/strata.lua)
add_custom_command(OUTPUT ${STRATA_STUBS}
  COMMAND $<TARGET_FILE:strata> stubs ${CMAKE_BINARY_DIR}/stubs
  DEPENDS strata
  COMMENT "LuaCATS stubs from the operation registry")
add_custom_target(strata_stubs ALL DEPENDS ${STRATA_STUBS})
include(GNUInstallDirs)
install(TARGETS strata RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${STRATA_STUBS} DESTINATION ${CMAKE_INSTALL_DATADIR}/strata/stubs)

# ---- benchmarks ----
file(GLOB STRATA_BENCH_SOURCES CONFIGURE_DEPENDS bench/*.c)
# bench_reduce compares with meshoptimizer: built only when it is installed
# (Debian: libmeshoptimizer-dev); the rest of the project never needs it.
list(REMOVE_ITEM STRATA_BENCH_SOURCES ${CMAKE_SOURCE_DIR}/bench/bench_reduce.c)
foreach(src ${STRATA_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE strata_runtime)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
endforeach()
find_package(meshoptimizer CONFIG QUIET)
if(meshoptimizer_FOUND)
  add_executable(bench_reduce bench/bench_reduce.c)
  target_link_libraries(bench_reduce PRIVATE strata_runtime meshoptimizer::meshoptimizer)
  set_target_properties(bench_reduce PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
else()
  message(STATUS "meshoptimizer not found: bench_reduce is not built")
endif()
# OpenMesh's DecimaterT on the same inputs (bench/README-reduce.md), for the
# study of its speed: not built by default (its templates take a while to
# compile); cmake --build build --target openmesh_decimate
add_executable(openmesh_decimate EXCLUDE_FROM_ALL bench/openmesh_decimate.cpp)
target_link_libraries(openmesh_decimate PRIVATE strata_runtime OpenMeshCore OpenMeshTools)
# OpenMesh's PropertyT::push_back copies a default (uninitialised) VectorT
# -g: perf report / annotate by source line (debug info leaves the code as it is)
target_compile_options(openmesh_decimate PRIVATE -g -Wno-maybe-uninitialized)
set_target_properties(openmesh_decimate PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)

# ---- tests ----
enable_testing()
include(tests/tests.cmake)

# ==== fuzzing (tests/fuzz; see docs/fuzzing.md, driven by bench/fuzz.sh) ====
# STRATA_FUZZ=ON builds one libFuzzer executable per reader, fuzz/fuzz_<reader>.
# Use a build folder of its own configured with clang
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DSTRATA_FUZZ=ON
# and build only the target strata_fuzzers. The readers are compiled again
# into strata_fuzz_io with coverage and the address and undefined-behaviour
# sanitizers: runtime/core, runtime/io and the two runtime/geo files they link
# (geo.c, grid.c). The OpenVDB / OpenSubdiv bridges are never built that way.
option(STRATA_FUZZ "Build the libFuzzer targets of tests/fuzz (needs clang)" OFF)
if(STRATA_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "STRATA_FUZZ needs clang (-fsanitize=fuzzer): configure with CC=clang CXX=clang++")
  endif()
  file(GLOB STRATA_FUZZ_IO_SOURCES CONFIGURE_DEPENDS runtime/core/*.c runtime/io/*.c)
  add_library(strata_fuzz_io STATIC EXCLUDE_FROM_ALL
    ${STRATA_FUZZ_IO_SOURCES} runtime/geo/geo.c runtime/geo/grid.c)
  target_include_directories(strata_fuzz_io PUBLIC runtime)
  # -UNDEBUG: keep assert() checks on while fuzzing, whatever the build type
  target_compile_options(strata_fuzz_io PUBLIC -g -O1 -UNDEBUG -fno-omit-frame-pointer
    -fsanitize=address,undefined -fno-sanitize-recover=undefined)
  target_compile_options(strata_fuzz_io PRIVATE -fsanitize=fuzzer-no-link)
  target_link_libraries(strata_fuzz_io PUBLIC PNG::PNG Threads::Threads m)
  add_custom_target(strata_fuzzers)
  foreach(reader obj ply glb json png)
    add_executable(fuzz_${reader} EXCLUDE_FROM_ALL tests/fuzz/fuzz_${reader}.c)
    target_compile_options(fuzz_${reader} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${reader} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(fuzz_${reader} PRIVATE strata_fuzz_io)
    set_target_properties(fuzz_${reader} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
    add_dependencies(strata_fuzzers fuzz_${reader})
  endforeach()
endif()
# ==== end of fuzzing ====
