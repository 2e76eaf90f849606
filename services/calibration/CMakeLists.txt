# calibration: the camera-to-robot correction from vision/touch centroid pairs, persisted.
proxfusion_add_library(calibration_core
  SOURCES core/src/correction.cpp
  PUBLIC_INCLUDE "${CMAKE_CURRENT_SOURCE_DIR}/core/include"
  PUBLIC_LINK proxfusion_common proxfusion_proto)

proxfusion_add_library(calibration_adapter
  SOURCES adapter/src/calibration_service.cpp
  PUBLIC_INCLUDE "${CMAKE_CURRENT_SOURCE_DIR}/adapter/include"
  PUBLIC_LINK calibration_core proxfusion_dds)
proxfusion_add_service(calibration SOURCES main.cpp LINK calibration_adapter)

if(PROXFUSION_BUILD_TESTS)
  proxfusion_add_test(calibration_core_test SOURCES test/correction_test.cpp
    LINK calibration_core LABELS unit)
  proxfusion_add_test(calibration_service_test SOURCES test/calibration_service_test.cpp
    LINK calibration_adapter LABELS unit)
endif()
