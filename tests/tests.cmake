# C unit tests: every tests/c/test_*.c is its own executable and ctest test.
file(GLOB STRATA_C_TESTS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/c/test_*.c)
foreach(src ${STRATA_C_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src} ${CMAKE_SOURCE_DIR}/tests/c/testutil.c)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests/c)
  target_link_libraries(${name} PRIVATE strata_runtime)
  if(name STREQUAL "test_host" OR name STREQUAL "test_lua_oom") # the host / Lua states with the embedded library
    target_link_libraries(${name} PRIVATE strata_lua)
  endif()
  target_compile_definitions(${name} PRIVATE STRATA_TEST_TMP="${CMAKE_BINARY_DIR}/test-tmp")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  add_test(NAME c.${name} COMMAND ${name})
endforeach()

# Lua tests: every tests/lua/test_*.lua runs under the strata binary (without
# the stage cache: a unit test computes what it checks; test_cache.sh tests it).
file(GLOB STRATA_LUA_TESTS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/lua/test_*.lua)
foreach(src ${STRATA_LUA_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_test(NAME lua.${name}
           COMMAND strata run ${src} --no-cache --out ${CMAKE_BINARY_DIR}/test-tmp/lua/${name}
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
endforeach()

# End-to-end tests: every tests/recipes/test_*.sh gets the strata binary and a scratch dir.
file(GLOB STRATA_E2E_TESTS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/recipes/test_*.sh)
foreach(src ${STRATA_E2E_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_test(NAME e2e.${name}
           COMMAND bash ${src} $<TARGET_FILE:strata> ${CMAKE_BINARY_DIR}/test-tmp/e2e/${name}
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
endforeach()

# ---- fuzz replays (tests/fuzz, docs/fuzzing.md) ----
# Every fuzz target also builds in the normal build, without libFuzzer, linked
# with tests/fuzz/replay.c: fuzz.replay.<reader> feeds it the seed corpus and
# the saved crash inputs of that reader. The libFuzzer build itself is
# STRATA_FUZZ in CMakeLists.txt (bench/fuzz.sh).
set(STRATA_FUZZ_READERS obj ply glb json png)
foreach(reader ${STRATA_FUZZ_READERS})
  add_executable(fuzz_replay_${reader}
    ${CMAKE_SOURCE_DIR}/tests/fuzz/replay.c ${CMAKE_SOURCE_DIR}/tests/fuzz/fuzz_${reader}.c)
  target_link_libraries(fuzz_replay_${reader} PRIVATE strata_runtime)
  set_target_properties(fuzz_replay_${reader} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  add_test(NAME fuzz.replay.${reader}
           COMMAND fuzz_replay_${reader} ${CMAKE_SOURCE_DIR}/tests/fuzz/corpus/${reader}
                   ${CMAKE_SOURCE_DIR}/tests/fuzz/crashes/${reader})
  set_tests_properties(fuzz.replay.${reader} PROPERTIES TIMEOUT 60)
endforeach()
