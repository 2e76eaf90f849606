# camera_capture: RGB-D frames (sim, replay, openni2) -> image, depth, camera_info, points.

# ---- core: frames, point cloud maths, replay folder and the device source (no DDS)
set(camera_capture_core_sources core/src/rgbd.cpp core/src/replay.cpp core/src/pcd_io.cpp core/src/replay_source.cpp)
find_path(OPENNI2_INCLUDE_DIR OpenNI.h PATH_SUFFIXES openni2)
find_library(OPENNI2_LIBRARY OpenNI2)
if(OPENNI2_INCLUDE_DIR AND OPENNI2_LIBRARY)
  message(STATUS "camera_capture: OpenNI2 source enabled (${OPENNI2_LIBRARY})")
  list(APPEND camera_capture_core_sources core/src/openni2_source.cpp)
  set(camera_capture_has_openni2 ON)
else()
  message(STATUS "camera_capture: OpenNI2 not found, the openni2 source reports itself unavailable")
  list(APPEND camera_capture_core_sources core/src/openni2_unavailable.cpp)
  set(camera_capture_has_openni2 OFF)
endif()
proxfusion_add_library(camera_capture_core
  SOURCES ${camera_capture_core_sources}
  PUBLIC_LINK proxfusion_common opencv_core
  PRIVATE_LINK opencv_imgproc opencv_imgcodecs proxfusion_proto pcl_io pcl_common
  PUBLIC_INCLUDE "${CMAKE_CURRENT_SOURCE_DIR}/core/include")
target_include_directories(camera_capture_core SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
if(camera_capture_has_openni2)
  target_include_directories(camera_capture_core SYSTEM PRIVATE "${OPENNI2_INCLUDE_DIR}")
  target_link_libraries(camera_capture_core PRIVATE "${OPENNI2_LIBRARY}")
  target_compile_definitions(camera_capture_core PUBLIC PROXFUSION_HAVE_OPENNI2=1)
endif()

# ---- adapter: IDL <-> core, the sim source, the publisher
proxfusion_add_library(camera_capture_adapter
  SOURCES adapter/src/camera_capture_adapter.cpp
  PUBLIC_LINK camera_capture_core proxfusion_transport
  PRIVATE_LINK opencv_imgproc
  PUBLIC_INCLUDE "${CMAKE_CURRENT_SOURCE_DIR}/adapter/include")

proxfusion_add_service(camera_capture SOURCES main.cpp LINK camera_capture_adapter proxfusion_dds proxfusion_proto)

if(PROXFUSION_BUILD_TESTS)
  proxfusion_add_test(camera_capture_core_test
    SOURCES test/point_cloud_test.cpp test/replay_test.cpp
    LINK camera_capture_core opencv_imgcodecs opencv_imgproc
    LABELS unit)
  proxfusion_add_test(camera_capture_adapter_test
    SOURCES test/camera_capture_adapter_test.cpp test/settings_defaults_test.cpp
    LINK camera_capture_adapter opencv_imgcodecs proxfusion_proto
    LABELS unit)
  proxfusion_add_test(camera_capture_service_test
    SOURCES test/camera_capture_service_test.cpp
    LINK proxfusion_test_harness opencv_imgcodecs
    LABELS integration DEPENDS camera_capture TIMEOUT 120)
endif()

proxfusion_add_benchmark(camera_capture_bench SOURCES bench/point_cloud_bench.cpp LINK camera_capture_adapter)
