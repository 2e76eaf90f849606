# Process supervision (no DDS): the launcher and the integration-test harness both use it.
proxfusion_add_library(proxfusion_launch
  SOURCES src/process.cpp src/supervisor.cpp
  PUBLIC_LINK proxfusion_proto proxfusion_common)

proxfusion_add_service(proxfusion-launch SOURCES launch_main.cpp LINK proxfusion_launch proxfusion_common)

if(PROXFUSION_BUILD_TESTS)
  proxfusion_add_test(launch_test SOURCES test/process_test.cpp test/supervisor_test.cpp
    LINK proxfusion_launch LABELS unit)
endif()
