# Fuzz targets, one per parser that takes bytes from outside. Each target source is built two ways:
#   - in tools/fuzz.sh's clang build (PROXFUSION_BUILD_FUZZERS, ASan + UBSan): <name>_fuzz, with
#     libFuzzer's main, which tools/fuzz.sh seeds and runs;
#   - in the ordinary build with tests: <name>_corpus, with corpus_main.cpp's main, which the
#     `fuzz` ctests run over the target's seeds and the inputs of every crash fuzzing found
#     (tools/fuzz/corpus/<name>/), so that CI replays them without clang.

if(PROXFUSION_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PROXFUSION_BUILD_FUZZERS needs clang (libFuzzer); tools/fuzz.sh configures one")
  endif()
elseif(NOT PROXFUSION_BUILD_TESTS)
  return()
endif()

function(proxfusion_add_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LINK;INCLUDES;SYSTEM_INCLUDES" ${ARGN})
  if(PROXFUSION_BUILD_FUZZERS)
    # The whole build is compiled with -fsanitize=fuzzer-no-link (CMAKE_CXX_FLAGS, from
    # tools/fuzz.sh), so the project's libraries report coverage; only the targets link libFuzzer's main.
    set(exe ${name}_fuzz)
    add_executable(${exe} ${ARG_SOURCES})
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
  else()
    set(exe ${name}_corpus)
    add_executable(${exe} corpus_main.cpp ${ARG_SOURCES})
  endif()
  target_link_libraries(${exe} PRIVATE proxfusion_warnings ${ARG_LINK})
  target_include_directories(${exe} PRIVATE ${ARG_INCLUDES})
  target_include_directories(${exe} SYSTEM PRIVATE ${ARG_SYSTEM_INCLUDES})
  target_compile_definitions(${exe} PRIVATE
    PROXFUSION_SOURCE_DIR="${PROXFUSION_SOURCE_DIR}"
    PROXFUSION_SHARED_DATA_DIR="${PROXFUSION_SHARED_DATA_DIR}")
endfunction()

# PCD: the check, then PCL's reader as perception's load_pcd calls it (perception's pcd_io.cpp
# alone: the rest of perception_core is not needed for it).
set(src "${PROXFUSION_SOURCE_DIR}")
proxfusion_add_fuzz_target(pcd
  SOURCES pcd_fuzz.cpp "${src}/services/perception/core/src/pcd_io.cpp"
  LINK proxfusion_common pcl_io pcl_common
  INCLUDES "${src}/services/perception/core/include" SYSTEM_INCLUDES ${PCL_INCLUDE_DIRS})

proxfusion_add_fuzz_target(serial_line SOURCES serial_line_fuzz.cpp LINK finger_sensing_core)

# Config textprotos: every schema's message, the (rules) checks, field locations, overrides.
proxfusion_add_fuzz_target(config SOURCES config_fuzz.cpp $<TARGET_OBJECTS:proxfusion_proto_objects>
  LINK proxfusion_common proxfusion_proto)

# Scene files: load_scene_file and build_world (meshes from the shared data).
proxfusion_add_fuzz_target(scene SOURCES scene_fuzz.cpp LINK robot_sim_core)

# CDR samples of every IDL type as a DataReader deserializes them, then the checks and
# conversions of the services that subscribe to them; the schema-driven codec on the same bytes.
proxfusion_add_fuzz_target(cdr SOURCES cdr_fuzz.cpp
  LINK proxfusion_dds proxfusion_idlcodec camera_capture_adapter perception_adapter)

# Replay recordings: a folder of frames (PNGs, camera_info.json, PCD files) as the replay source
# lists and loads it; the seed is a frame the simulator renders (robot_sim_core).
find_package(ZLIB REQUIRED)
proxfusion_add_fuzz_target(replay SOURCES replay_fuzz.cpp LINK camera_capture_adapter robot_sim_core ZLIB::ZLIB)

# The `fuzz` ctests: each target's corpus run over its seeds (the files tools/fuzz.sh seeds it
# with, or those the target writes itself) and its committed crash inputs. A crash fails the test.
if(PROXFUSION_BUILD_TESTS AND NOT PROXFUSION_BUILD_FUZZERS)
  set(corpus "${CMAKE_CURRENT_SOURCE_DIR}/corpus")
  set(inputs_pcd "${corpus}/pcd" "${PROXFUSION_SHARED_DATA_DIR}/pcl")
  set(inputs_serial_line "${corpus}/serial_line")
  set(inputs_config "${src}/deploy/config" "${src}/deploy/launch")
  set(inputs_scene "${src}/deploy/scenes")
  foreach(target pcd serial_line config scene)
    add_test(NAME fuzz_${target} COMMAND ${target}_corpus ${inputs_${target}})
  endforeach()
  # cdr and replay write their own seeds (PROXFUSION_FUZZ_WRITE_SEEDS), into a folder of the test's.
  foreach(target cdr replay)
    set(seeds "${CMAKE_CURRENT_BINARY_DIR}/seeds/${target}")
    add_test(NAME fuzz_${target}
      COMMAND sh -c "rm -rf \"$1\" && mkdir -p \"$1\" && PROXFUSION_FUZZ_WRITE_SEEDS=\"$1\" \"$0\" && \"$0\" \"$1\""
              $<TARGET_FILE:${target}_corpus> "${seeds}")
  endforeach()
  foreach(target pcd serial_line config scene cdr replay)
    set_tests_properties(fuzz_${target} PROPERTIES LABELS fuzz TIMEOUT 300)
  endforeach()
endif()
