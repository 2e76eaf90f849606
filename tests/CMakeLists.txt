# Contract and integration tests. Integration tests start the real service executables over
# loopback DDS through the harness in harness/ (each test on a domain of its own).

proxfusion_add_library(proxfusion_test_harness
  SOURCES harness/src/test_system.cpp
  PUBLIC_LINK proxfusion_dds proxfusion_launch
  PUBLIC_INCLUDE "${CMAKE_CURRENT_SOURCE_DIR}/harness/include")
target_compile_definitions(proxfusion_test_harness PRIVATE
  PROXFUSION_SOURCE_DIR="${PROXFUSION_SOURCE_DIR}"
  PROXFUSION_SHARED_DATA_DIR="${PROXFUSION_SHARED_DATA_DIR}"
  PROXFUSION_BINARY_DIR="${CMAKE_BINARY_DIR}"
  PROXFUSION_BIN_DIR="${CMAKE_BINARY_DIR}/bin")

proxfusion_add_service(contract_peer SOURCES contract/contract_peer.cpp LINK proxfusion_dds)

proxfusion_add_test(ros2_idl_conformance_test SOURCES contract/ros2_idl_conformance_test.cpp
  LINK proxfusion_idlcodec LABELS contract)
proxfusion_add_test(contract_roundtrip_test SOURCES contract/contract_roundtrip_test.cpp
  LINK proxfusion_test_harness proxfusion_idlcodec fastrtps LABELS integration DEPENDS contract_peer TIMEOUT 180)

# Links every generated .pb.cc object so the schemas named in shipped files are all registered.
proxfusion_add_test(shipped_config_test SOURCES contract/shipped_config_test.cpp $<TARGET_OBJECTS:proxfusion_proto_objects>
  LINK proxfusion_common proxfusion_proto LABELS contract)

proxfusion_add_test(exploration_integration_test SOURCES integration/exploration_integration_test.cpp
  LINK proxfusion_test_harness LABELS integration DEPENDS robot_sim finger_sensing exploration TIMEOUT 400)

proxfusion_add_test(handle_search_integration_test SOURCES integration/handle_search_integration_test.cpp
  LINK proxfusion_test_harness LABELS integration DEPENDS robot_sim finger_sensing exploration TIMEOUT 400)

proxfusion_add_test(scene_calibration_test SOURCES integration/scene_calibration_test.cpp
  LINK proxfusion_test_harness proxfusion_proto LABELS integration
  DEPENDS robot_sim camera_capture artag_extrinsics perception finger_sensing calibration exploration coordinator
  TIMEOUT 900)  # five runs of Table I; 413 s for four under a load average of 14

proxfusion_add_test(handle_experiment_test SOURCES integration/handle_experiment_test.cpp
  LINK proxfusion_test_harness proxfusion_proto LABELS integration
  DEPENDS robot_sim camera_capture artag_extrinsics perception finger_sensing calibration exploration coordinator
  TIMEOUT 600)

proxfusion_add_test(occluded_search_test SOURCES integration/occluded_search_test.cpp
  LINK proxfusion_test_harness proxfusion_proto LABELS integration
  DEPENDS robot_sim camera_capture artag_extrinsics perception finger_sensing calibration exploration coordinator
  TIMEOUT 500)

proxfusion_add_test(finger_sim_integration_test SOURCES integration/finger_sim_integration_test.cpp
  LINK proxfusion_test_harness proxfusion_robot_model LABELS integration DEPENDS robot_sim finger_sensing TIMEOUT 300)

proxfusion_add_service(frame_sharing_peer SOURCES integration/frame_sharing_peer.cpp LINK proxfusion_dds)
proxfusion_add_test(frame_sharing_restart_test SOURCES integration/frame_sharing_restart_test.cpp
  LINK proxfusion_launch LABELS integration DEPENDS frame_sharing_peer TIMEOUT 200)

proxfusion_add_test(restart_rediscovery_test SOURCES integration/restart_rediscovery_test.cpp
  LINK proxfusion_test_harness LABELS integration DEPENDS calibration TIMEOUT 200)

proxfusion_add_test(active_standby_test SOURCES integration/active_standby_test.cpp
  LINK proxfusion_test_harness LABELS integration DEPENDS calibration TIMEOUT 200)
