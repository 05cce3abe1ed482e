# Small helpers so every module's CMakeLists reads the same way.

set(ANS_WARNINGS -Wall -Wextra -Wpedantic -Wshadow=local -Wno-unused-parameter)
if(ANS_WERROR)
  list(APPEND ANS_WARNINGS -Werror)
endif()

# ans_add_library(NAME SOURCES a.cpp ... DEPS dep ... [PRIVATE_DEPS dep ...])
# Include root is the repository root: #include "server/scene/mesh.h".
function(ans_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/generated)
  target_compile_options(${name} PRIVATE ${ANS_WARNINGS})
  target_link_libraries(${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
endfunction()

# ans_add_test(NAME SOURCES a_test.cpp ... DEPS lib ... [LABELS l ...] [TIMEOUT s])
# One executable per test folder; each TEST() becomes its own ctest entry.
function(ans_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_compile_options(${name} PRIVATE ${ANS_WARNINGS})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_precompile_headers(${name} PRIVATE <gtest/gtest.h> <vector> <string>)
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  # Sanitizer builds run several times slower (scripts/test.sh sets the scale there).
  math(EXPR ARG_TIMEOUT "${ARG_TIMEOUT} * ${ANS_TEST_TIMEOUT_SCALE}")
  target_compile_definitions(${name} PRIVATE ANS_TEST_TIMEOUT_SCALE=${ANS_TEST_TIMEOUT_SCALE})
  gtest_discover_tests(${name}
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR}
    PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${ARG_LABELS}"
    DISCOVERY_TIMEOUT 60)
endfunction()
