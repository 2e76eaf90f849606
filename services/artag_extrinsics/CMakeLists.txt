# artag_extrinsics: the camera-to-robot transform X_BaseCamera from an AprilTag on the wrist.

# ---- core: detection, tag pose, time pairing with the wrist, windowed robust average (no DDS)
proxfusion_add_library(artag_extrinsics_core
  SOURCES core/src/tag_detector.cpp core/src/tag_pose.cpp core/src/extrinsics.cpp
  PUBLIC_LINK proxfusion_common opencv_core
  PRIVATE_LINK apriltag::apriltag apriltag::apriltag-utils opencv_imgproc opencv_calib3d
  PUBLIC_INCLUDE "${CMAKE_CURRENT_SOURCE_DIR}/core/include")

# ---- synthetic tag images for tests and benchmarks (no DDS)
proxfusion_add_library(artag_extrinsics_testing
  SOURCES test/support/tag_render.cpp test/support/cases.cpp
  PUBLIC_LINK artag_extrinsics_core
  PRIVATE_LINK opencv_imgproc
  PUBLIC_INCLUDE "${CMAKE_CURRENT_SOURCE_DIR}/test/support/include")

# ---- adapter: IDL <-> core, subscriptions and the latched outputs
proxfusion_add_library(artag_extrinsics_adapter
  SOURCES adapter/src/artag_extrinsics_adapter.cpp
  PUBLIC_LINK artag_extrinsics_core proxfusion_transport
  PRIVATE_LINK proxfusion_proto opencv_imgproc
  PUBLIC_INCLUDE "${CMAKE_CURRENT_SOURCE_DIR}/adapter/include")

proxfusion_add_service(artag_extrinsics SOURCES main.cpp LINK artag_extrinsics_adapter proxfusion_dds proxfusion_proto)

if(PROXFUSION_BUILD_TESTS)
  proxfusion_add_test(artag_extrinsics_core_test
    SOURCES test/tag_frame_test.cpp test/extrinsics_test.cpp
    LINK artag_extrinsics_testing opencv_imgproc
    LABELS unit)
  # One test case per reference photo (libapriltag's own regression data).
  proxfusion_add_test(artag_tag_reference_test
    SOURCES test/tag_detector_reference_test.cpp
    LINK artag_extrinsics_core apriltag::apriltag-utils opencv_imgcodecs
    LABELS unit)
  proxfusion_add_test(artag_extrinsics_adapter_test
    SOURCES test/artag_extrinsics_adapter_test.cpp
    LINK artag_extrinsics_adapter artag_extrinsics_testing proxfusion_proto
    LABELS unit)
  proxfusion_add_test(artag_tag_pose_accuracy_test
    SOURCES test/tag_pose_accuracy_test.cpp
    LINK artag_extrinsics_testing
    LABELS unit)
endif()

proxfusion_add_benchmark(artag_extrinsics_bench SOURCES bench/tag_detection_bench.cpp
  LINK artag_extrinsics_testing opencv_imgproc opencv_imgcodecs)

# The camera chain over loopback DDS with the real camera_capture and artag_extrinsics.
if(PROXFUSION_BUILD_TESTS)
  proxfusion_add_test(camera_chain_integration_test
    SOURCES test/camera_chain_integration_test.cpp
    LINK proxfusion_test_harness artag_extrinsics_testing
    LABELS integration DEPENDS camera_capture artag_extrinsics TIMEOUT 240)
  # The `proxfusion detect-tags` command (tools/cli/cmd_detect_tags.cpp), run as a process.
  proxfusion_add_test(detect_tags_cli_test
    SOURCES test/detect_tags_cli_test.cpp
    LINK artag_extrinsics_testing proxfusion_proto proxfusion_cli_json opencv_imgcodecs opencv_imgproc
    LABELS unit DEPENDS proxfusion)
endif()

if(PROXFUSION_BUILD_TESTS)
  # Against the simulator's renders and ground truth (robot_sim_core is a test-only dependency).
  proxfusion_add_test(artag_sim_render_truth_test SOURCES test/sim_render_truth_test.cpp
    LINK artag_extrinsics_testing robot_sim_core LABELS unit TIMEOUT 300)
endif()
