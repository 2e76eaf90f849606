add_subdirectory(launch)
add_subdirectory(cli)
add_subdirectory(bench)
add_subdirectory(fuzz)

# The container test (tools/container-test.sh): images from this build's release binaries, part
# of the system under compose, a subscriber in another container, a kill -9 and a restart.
# Skipped (exit 77) where there is no Docker engine; `ctest -L container` runs it alone,
# `ctest -LE container` leaves it out.
if(PROXFUSION_BUILD_TESTS)
  add_test(NAME container_test COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/container-test.sh")
  set_tests_properties(container_test PROPERTIES
    LABELS container
    SKIP_RETURN_CODE 77
    TIMEOUT 900
    RUN_SERIAL TRUE
    ENVIRONMENT "BUILD_DIR=${CMAKE_BINARY_DIR}")
endif()
