# One folder per service, each with the same layout:
#   core/      the algorithms: a *_core library with only std/Eigen/PCL/OpenCV types, no DDS
#   adapter/   IDL <-> core conversion and the wiring to the Node (unit-tested with FakeNode)
#   main.cpp   run_service(...) with the service's config
#   test/      unit tests of core and adapter; integration tests live in tests/integration
foreach(service robot_sim camera_capture artag_extrinsics perception finger_sensing calibration exploration coordinator)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${service}/CMakeLists.txt")
    add_subdirectory(${service})
  endif()
endforeach()
