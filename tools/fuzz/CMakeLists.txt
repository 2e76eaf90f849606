# libFuzzer targets, one per parser that takes bytes from outside (tools/fuzz.sh builds them in a
# clang build of their own with ASan + UBSan, seeds and runs them), and the fuzz smoke ctests of
# the ordinary build.

if(PROXFUSION_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PROXFUSION_BUILD_FUZZERS needs clang (libFuzzer); tools/fuzz.sh configures one")
  endif()
  # The whole build is compiled with -fsanitize=fuzzer-no-link (CMAKE_CXX_FLAGS, from tools/fuzz.sh),
  # so the project's libraries report coverage; only the targets link libFuzzer's main.
  function(proxfusion_add_fuzzer name)
    cmake_parse_arguments(ARG "" "" "SOURCES;LINK" ${ARGN})
    add_executable(${name}_fuzz ${ARG_SOURCES})
    target_link_libraries(${name}_fuzz PRIVATE proxfusion_warnings ${ARG_LINK})
    target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
    target_compile_definitions(${name}_fuzz PRIVATE
      PROXFUSION_SOURCE_DIR="${PROXFUSION_SOURCE_DIR}"
      PROXFUSION_SHARED_DATA_DIR="${PROXFUSION_SHARED_DATA_DIR}")
    set_property(GLOBAL APPEND PROPERTY PROXFUSION_FUZZERS ${name}_fuzz)
  endfunction()

  set(src "${PROXFUSION_SOURCE_DIR}")
  # PCD: the check, then PCL's reader as perception's load_pcd calls it (perception's pcd_io.cpp
  # alone: the rest of perception_core is not needed for it).
  proxfusion_add_fuzzer(pcd
    SOURCES pcd_fuzz.cpp "${src}/services/perception/core/src/pcd_io.cpp"
    LINK proxfusion_common pcl_io pcl_common)
  target_include_directories(pcd_fuzz PRIVATE "${src}/services/perception/core/include")
  target_include_directories(pcd_fuzz SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})

  proxfusion_add_fuzzer(serial_line SOURCES serial_line_fuzz.cpp LINK finger_sensing_core)

  # Config textprotos: every schema's message, the (rules) checks, field locations, overrides.
  proxfusion_add_fuzzer(config SOURCES config_fuzz.cpp $<TARGET_OBJECTS:proxfusion_proto_objects>
    LINK proxfusion_common proxfusion_proto)

  # Scene files: load_scene_file and build_world (meshes from the shared data).
  proxfusion_add_fuzzer(scene SOURCES scene_fuzz.cpp LINK robot_sim_core)

  # CDR samples of every IDL type as a DataReader deserializes them, then the checks and
  # conversions of the services that subscribe to them; the schema-driven codec on the same bytes.
  proxfusion_add_fuzzer(cdr SOURCES cdr_fuzz.cpp
    LINK proxfusion_dds proxfusion_idlcodec camera_capture_adapter perception_adapter)

  # Replay recordings: a folder of frames (PNGs, camera_info.json, PCD files) as the replay source
  # lists and loads it; the seed is a frame the simulator renders (robot_sim_core).
  find_package(ZLIB REQUIRED)
  proxfusion_add_fuzzer(replay SOURCES replay_fuzz.cpp LINK camera_capture_adapter robot_sim_core ZLIB::ZLIB)
endif()

# Fuzz smoke (label `fuzz`): each target a few seconds over its seed corpus, when tools/fuzz.sh
# has built them into build-fuzz (FUZZ_DIR); skipped (exit 77) when it has not.
if(PROXFUSION_BUILD_TESTS)
  foreach(target pcd serial_line config scene cdr replay)
    add_test(NAME fuzz_${target} COMMAND "${PROXFUSION_SOURCE_DIR}/tools/fuzz.sh" --smoke ${target})
    set_tests_properties(fuzz_${target} PROPERTIES
      LABELS fuzz
      SKIP_RETURN_CODE 77
      TIMEOUT 120
      ENVIRONMENT "FUZZ_DIR=${PROXFUSION_SOURCE_DIR}/build-fuzz;FUZZ_SECONDS=5")
  endforeach()
endif()
