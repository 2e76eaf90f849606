# perception: table segmentation, clustering, recognition, tracking and vision handle detection
# (issue 5, paper §IV.A-C and §VI.B); recognition of the fingers' proximity clouds (issue 13).
#
#   perception_core     the algorithms; PCL only inside core/src/{segmentation,recognition,pcd_io}.cpp
#   perception_adapter  PointCloud2/TransformStamped <-> core, the Node wiring (no PCL)
#   perception          the service executable
#   perception_models   the model library, built by `proxfusion build-models` into the build tree

proxfusion_add_library(perception_core
  SOURCES core/src/cloud.cpp core/src/table.cpp core/src/clustering.cpp core/src/tracker.cpp core/src/handle.cpp
          core/src/pipeline.cpp core/src/model_library.cpp core/src/settings.cpp core/src/report.cpp
          core/src/segmentation.cpp core/src/recognition.cpp core/src/pcd_io.cpp core/src/touch_recognition.cpp
  PUBLIC_LINK proxfusion_common proxfusion_mesh
  PRIVATE_LINK proxfusion_proto ${PCL_LIBRARIES}
  PUBLIC_INCLUDE "${CMAKE_CURRENT_SOURCE_DIR}/core/include")
target_include_directories(perception_core SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(perception_core PRIVATE ${PCL_DEFINITIONS})

proxfusion_add_library(perception_adapter
  SOURCES adapter/src/adapter.cpp
  PUBLIC_LINK perception_core proxfusion_transport proxfusion_proto
  PUBLIC_INCLUDE "${CMAKE_CURRENT_SOURCE_DIR}/adapter/include")

proxfusion_add_service(perception SOURCES main.cpp LINK perception_adapter proxfusion_dds)

# The model library the service loads, made at build time from the shipped recipe.
set(PERCEPTION_MODEL_SPEC "${PROXFUSION_SOURCE_DIR}/deploy/config/perception_models.textproto")
set(PERCEPTION_MODELS_FILE "${CMAKE_BINARY_DIR}/share/proxfusion/perception_models.pb" CACHE INTERNAL "")
add_custom_command(
  OUTPUT "${PERCEPTION_MODELS_FILE}"
  COMMAND "${CMAKE_COMMAND}" -E make_directory "${CMAKE_BINARY_DIR}/share/proxfusion"
  COMMAND $<TARGET_FILE:proxfusion> build-models --spec "${PERCEPTION_MODEL_SPEC}" --out "${PERCEPTION_MODELS_FILE}"
          --data-dir "${PROXFUSION_SHARED_DATA_DIR}"
  DEPENDS proxfusion "${PERCEPTION_MODEL_SPEC}"
          "${PROXFUSION_SHARED_DATA_DIR}/ycb/025_mug/mug_visual.obj"
          "${PROXFUSION_SHARED_DATA_DIR}/ycb/024_bowl/bowl_visual.obj"
          "${PROXFUSION_SHARED_DATA_DIR}/ycb/005_tomato_soup_can/tomato_soup_can_visual.obj"
          "${PROXFUSION_SHARED_DATA_DIR}/pcl/milk.pcd"
  COMMENT "proxfusion build-models: perception model library"
  VERBATIM)
add_custom_target(perception_models ALL DEPENDS "${PERCEPTION_MODELS_FILE}")

if(PROXFUSION_BUILD_TESTS OR PROXFUSION_BUILD_BENCHMARKS)
  # Synthetic scenes (ray-cast table, boxes and meshes) and finger proximity clouds, shared by
  # tests and benchmarks.
  proxfusion_add_library(perception_test_support
    SOURCES test/support/synthetic_scene.cpp test/support/finger_cloud.cpp
    PUBLIC_LINK perception_core
    PUBLIC_INCLUDE "${CMAKE_CURRENT_SOURCE_DIR}/test")
endif()

if(PROXFUSION_BUILD_TESTS)
  proxfusion_add_test(perception_core_test
    SOURCES test/segmentation_test.cpp test/recognition_test.cpp test/synthetic_scene_test.cpp test/tracker_test.cpp
            test/handle_test.cpp test/settings_test.cpp test/touch_recognition_test.cpp
    LINK perception_test_support proxfusion_proto
    LABELS unit
    DEPENDS perception_models)
  target_compile_definitions(perception_core_test PRIVATE PERCEPTION_MODELS_FILE="${PERCEPTION_MODELS_FILE}")

  proxfusion_add_test(perception_adapter_test
    SOURCES test/adapter_test.cpp
    LINK perception_adapter perception_test_support
    LABELS unit
    DEPENDS perception_models)
  target_compile_definitions(perception_adapter_test PRIVATE PERCEPTION_MODELS_FILE="${PERCEPTION_MODELS_FILE}")

  # The CLI's perception commands, run as processes.
  proxfusion_add_test(perception_cli_test
    SOURCES test/cli_test.cpp
    LINK perception_core proxfusion_proto proxfusion_cli_json
    LABELS integration
    DEPENDS proxfusion perception_models)
  target_compile_definitions(perception_cli_test PRIVATE PERCEPTION_MODELS_FILE="${PERCEPTION_MODELS_FILE}")

  # The real executable over loopback DDS (the harness starts it with the shipped config).
  proxfusion_add_test(perception_integration_test
    SOURCES test/perception_integration_test.cpp
    LINK proxfusion_test_harness perception_test_support
    LABELS integration
    DEPENDS perception perception_models
    TIMEOUT 180)
  target_compile_definitions(perception_integration_test PRIVATE PERCEPTION_MODELS_FILE="${PERCEPTION_MODELS_FILE}")
endif()

proxfusion_add_benchmark(perception_bench SOURCES bench/perception_bench.cpp LINK perception_adapter perception_test_support)
# Needs the test harness (it starts camera_capture and perception), which exists with the tests.
if(PROXFUSION_BUILD_TESTS)
proxfusion_add_benchmark(frame_to_objects_bench SOURCES bench/frame_to_objects_bench.cpp
  LINK perception_test_support proxfusion_test_harness)
if(TARGET frame_to_objects_bench)
  target_compile_definitions(frame_to_objects_bench PRIVATE PERCEPTION_MODELS_FILE="${PERCEPTION_MODELS_FILE}")
  add_dependencies(frame_to_objects_bench perception_models camera_capture perception)
endif()
endif()
if(TARGET perception_bench)
  target_compile_definitions(perception_bench PRIVATE PERCEPTION_MODELS_FILE="${PERCEPTION_MODELS_FILE}")
  add_dependencies(perception_bench perception_models)
endif()
