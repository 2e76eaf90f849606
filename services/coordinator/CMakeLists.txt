# coordinator: sequences the experiments across the services and writes the reports.
proxfusion_add_library(coordinator_core
  SOURCES core/src/scene_calibration_report.cpp core/src/cube_selection.cpp core/src/scene_calibration.cpp
          core/src/handle_experiment.cpp core/src/handle_report.cpp core/src/plot.cpp core/src/occluded_search.cpp
          core/src/occluded_report.cpp core/src/progress.cpp
  PUBLIC_INCLUDE "${CMAKE_CURRENT_SOURCE_DIR}/core/include"
  PUBLIC_LINK proxfusion_common proxfusion_proto proxfusion_mesh
  PRIVATE_LINK opencv_core opencv_imgproc opencv_imgcodecs)

proxfusion_add_library(coordinator_adapter
  SOURCES adapter/src/coordinator_service.cpp
  PUBLIC_INCLUDE "${CMAKE_CURRENT_SOURCE_DIR}/adapter/include"
  PUBLIC_LINK coordinator_core proxfusion_dds proxfusion_robot_model)
proxfusion_add_service(coordinator SOURCES main.cpp LINK coordinator_adapter)

if(PROXFUSION_BUILD_TESTS)
  proxfusion_add_test(coordinator_core_test SOURCES test/scene_calibration_report_test.cpp test/cube_selection_test.cpp
    test/scene_calibration_test.cpp test/handle_experiment_test.cpp test/occluded_search_test.cpp
    LINK coordinator_core calibration_core LABELS unit)
endif()
