cmake_minimum_required(VERSION 3.22)
project(proxfusion VERSION 0.1.0 LANGUAGES C CXX)

# proxfusion: RGB-D camera + finger proximity/contact sensing, fused over Fast DDS.
# Layout: idl/ (DDS IDL + Protobuf schemas), common/ (shared libraries), services/ (one folder per
# service: core library, DDS adapter, main), tools/ (CLI, launcher), tests/ (contract and
# integration tests), deploy/ (DDS profiles, configs, compose), docker/ (images).

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PROXFUSION_BUILD_TESTS "Build unit, contract and integration tests" ON)
option(PROXFUSION_BUILD_BENCHMARKS "Build Google Benchmark programs" ON)
# libFuzzer targets (tools/fuzz/): needs clang; tools/fuzz.sh configures such a build (build-fuzz).
option(PROXFUSION_BUILD_FUZZERS "Build the libFuzzer targets of tools/fuzz (clang only)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(ProxfusionHelpers)

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Protobuf REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(PCL 1.10 REQUIRED COMPONENTS common io kdtree search filters features sample_consensus
             segmentation recognition registration)
find_package(apriltag REQUIRED)
find_program(FASTDDSGEN_EXECUTABLE fastddsgen REQUIRED)

if(PROXFUSION_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()
if(PROXFUSION_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# Where services find shipped data at run time (configs, DDS profiles, scenes, meshes).
set(PROXFUSION_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
set(PROXFUSION_SHARED_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder with the shared reference data (meshes, AprilTag photos, PCL clouds)")

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(services)
add_subdirectory(tools)
if(PROXFUSION_BUILD_TESTS)
  add_subdirectory(tests)
endif()
