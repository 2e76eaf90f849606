# finger_sensing: the 16 finger proximity/contact sensors -> distances (Equation 1), contacts,
# sensor poses and proximity point clouds. Layers: core (no DDS, no IDL types), adapter (IDL <->
# core, the Node wiring), main.cpp (run_service).

proxfusion_add_library(finger_sensing_core
  SOURCES core/src/calibration.cpp core/src/sensor_model.cpp core/src/fit.cpp core/src/contact_detector.cpp
          core/src/pairing.cpp core/src/finger_processor.cpp core/src/scan.cpp core/src/base_measurement.cpp
          core/src/link.cpp core/src/serial_link.cpp
  PUBLIC_INCLUDE "${CMAKE_CURRENT_SOURCE_DIR}/core/include"
  PUBLIC_LINK proxfusion_common proxfusion_robot_model
  PRIVATE_LINK proxfusion_proto)

proxfusion_add_library(finger_sensing_adapter
  SOURCES adapter/src/convert.cpp adapter/src/sim_link.cpp adapter/src/finger_sensing_adapter.cpp
  PUBLIC_INCLUDE "${CMAKE_CURRENT_SOURCE_DIR}/adapter/include"
  PUBLIC_LINK finger_sensing_core proxfusion_transport proxfusion_proto)

proxfusion_add_service(finger_sensing SOURCES main.cpp LINK finger_sensing_adapter proxfusion_dds)

# Samples of the sensor model (issue 6) for `proxfusion finger-calibrate`: how the shipped
# calibration file was made (README).
add_executable(finger_model_samples tools/finger_model_samples.cpp)
target_link_libraries(finger_model_samples PRIVATE proxfusion_warnings finger_sensing_core)

if(PROXFUSION_BUILD_TESTS)
  proxfusion_add_test(finger_sensing_core_test
    SOURCES test/calibration_test.cpp test/fit_test.cpp test/contact_detector_test.cpp test/pairing_test.cpp
            test/finger_processor_test.cpp test/base_measurement_test.cpp test/serial_line_test.cpp
    LINK finger_sensing_core
    LABELS unit)
  proxfusion_add_test(finger_serial_link_test
    SOURCES test/serial_link_pty_test.cpp
    LINK finger_sensing_core util
    LABELS unit TIMEOUT 60)
  proxfusion_add_test(finger_sensing_adapter_test
    SOURCES test/finger_sensing_adapter_test.cpp
    LINK finger_sensing_adapter util
    LABELS unit)
  # Over loopback DDS with the real executable; the test process plays the simulator.
  proxfusion_add_test(finger_sensing_dds_test
    SOURCES test/finger_sensing_dds_test.cpp
    LINK proxfusion_test_harness finger_sensing_core
    LABELS integration DEPENDS finger_sensing TIMEOUT 180)
endif()



proxfusion_add_benchmark(finger_sensing_bench
  SOURCES bench/finger_sensing_bench.cpp
  LINK finger_sensing_adapter proxfusion_test_harness)
if(TARGET finger_sensing_bench)
  add_dependencies(finger_sensing_bench finger_sensing)
endif()
