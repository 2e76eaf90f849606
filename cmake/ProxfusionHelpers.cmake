# Helpers that keep every target of the project built the same way.
#
#   proxfusion_add_library(NAME SOURCES ... [PUBLIC_LINK ...] [PRIVATE_LINK ...])
#   proxfusion_add_service(NAME SOURCES ... LINK ...)       -> executable `NAME` in bin/
#   proxfusion_add_test(NAME SOURCES ... LINK ... [LABELS ...] [TIMEOUT s])
#   proxfusion_add_benchmark(NAME SOURCES ... LINK ...)
#
# Warnings come from one interface target, `proxfusion_warnings`; generated code does not use it.

# Third-party headers come in as system headers (imported targets, SYSTEM include folders,
# generated code), so these warnings are the project's own. PROXFUSION_WARNINGS_AS_ERRORS makes
# them errors; tools/test.sh turns it on when CI is set (a clean build prints none).
add_library(proxfusion_warnings INTERFACE)
target_compile_options(proxfusion_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wnon-virtual-dtor -Woverloaded-virtual -Wcast-align
  -Wno-unused-parameter)
option(PROXFUSION_WARNINGS_AS_ERRORS "Make the project's own compiler warnings errors (CI)" OFF)
if(PROXFUSION_WARNINGS_AS_ERRORS)
  target_compile_options(proxfusion_warnings INTERFACE -Werror)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
set(PROXFUSION_TEST_TIMEOUT_SCALE 1 CACHE STRING "Factor on every test's ctest timeout (sanitizer builds)")

function(proxfusion_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_LINK;PRIVATE_LINK;PUBLIC_INCLUDE" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  if(ARG_PUBLIC_INCLUDE)
    target_include_directories(${name} PUBLIC ${ARG_PUBLIC_INCLUDE})
  else()
    target_include_directories(${name} PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
  endif()
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC_LINK} PRIVATE proxfusion_warnings ${ARG_PRIVATE_LINK})
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

function(proxfusion_add_service name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LINK" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE proxfusion_warnings ${ARG_LINK})
  set_property(GLOBAL APPEND PROPERTY PROXFUSION_EXECUTABLES ${name})
endfunction()

# Every test runs with the project's data folders in its environment and, for tests that touch
# DDS, on a domain id of its own (the harness derives it from the process id).
function(proxfusion_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LINK;LABELS;DEPENDS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE proxfusion_warnings GTest::gtest GTest::gmock GTest::gtest_main ${ARG_LINK})
  target_compile_definitions(${name} PRIVATE
    PROXFUSION_SOURCE_DIR="${PROXFUSION_SOURCE_DIR}"
    PROXFUSION_SHARED_DATA_DIR="${PROXFUSION_SHARED_DATA_DIR}"
    PROXFUSION_BINARY_DIR="${CMAKE_BINARY_DIR}"
    PROXFUSION_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  # Instrumented builds (tools/sanitize.sh) run several times slower: their ctest timeouts scale.
  math(EXPR ARG_TIMEOUT "${ARG_TIMEOUT} * ${PROXFUSION_TEST_TIMEOUT_SCALE}")
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${ARG_LABELS}"
    ENVIRONMENT "PROXFUSION_SOURCE_DIR=${PROXFUSION_SOURCE_DIR};PROXFUSION_BIN_DIR=${CMAKE_BINARY_DIR}/bin")
  # An integration test runs a whole system of service processes whose motions and timeouts are
  # in wall time: it takes two of ctest's slots, so that on the 2-core machine `ctest -j2` (as
  # tools/test.sh runs it) pairs unit tests but runs a system alone.
  if("integration" IN_LIST ARG_LABELS)
    set_tests_properties(${name} PROPERTIES PROCESSORS 2)
  endif()
  if(ARG_DEPENDS)
    add_dependencies(${name} ${ARG_DEPENDS})
  endif()
endfunction()

function(proxfusion_add_benchmark name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LINK" ${ARGN})
  if(NOT PROXFUSION_BUILD_BENCHMARKS)
    return()
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE proxfusion_warnings benchmark::benchmark ${ARG_LINK})
  target_compile_definitions(${name} PRIVATE
    PROXFUSION_SOURCE_DIR="${PROXFUSION_SOURCE_DIR}"
    PROXFUSION_SHARED_DATA_DIR="${PROXFUSION_SHARED_DATA_DIR}"
    PROXFUSION_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
  set_property(GLOBAL APPEND PROPERTY PROXFUSION_BENCHMARKS ${name})
endfunction()
