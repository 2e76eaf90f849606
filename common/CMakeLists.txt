# Shared libraries of every service. Layers, from the bottom:
#   proxfusion_common     logging, config loading, geometry/time, executor, diagnostics, signals,
#                         Protobuf geometry <-> Eigen (proto_geometry.h) (no DDS, no IDL types)
#   proxfusion_mesh       triangle meshes: OBJ reader, primitives, ray casting, z-buffer depth
#                         rendering, surface sampling (Eigen only; the simulator and perception)
#   proxfusion_transport  the typed Node interface, the in-process fake, IDL <-> Eigen conversions
#                         and message validation (IDL types, no Fast DDS headers)
#   proxfusion_dds        the Fast DDS Node and the shared service main()
#   proxfusion_idlcodec   IDL reader and schema-driven CDR codec (tools and contract tests)

proxfusion_add_library(proxfusion_common
  SOURCES src/log.cpp src/config.cpp src/geometry.cpp src/executor.cpp src/diagnostics.cpp src/stop_signal.cpp
          src/shm_cleanup.cpp src/filesystem.cpp src/durable_store.cpp src/proto_geometry.cpp src/pcd_header.cpp
          src/back_projection.cpp
  PUBLIC_LINK Eigen3::Eigen Threads::Threads
  PRIVATE_LINK proxfusion_proto)
# shared_data_dir()'s fallback when PROXFUSION_SHARED_DATA is unset.
target_compile_definitions(proxfusion_common PRIVATE PROXFUSION_SHARED_DATA_DIR="${PROXFUSION_SHARED_DATA_DIR}")

proxfusion_add_library(proxfusion_mesh
  SOURCES src/mesh/triangle_mesh.cpp src/mesh/ray_cast.cpp src/mesh/depth_render.cpp src/mesh/surface_distance.cpp
  PUBLIC_LINK proxfusion_common)
# Ray casting (the finger sensors) and rendering are the simulator's hot paths.
target_compile_options(proxfusion_mesh PRIVATE -O3)

# The gripper and its sensors (no DDS): shared by the simulator, finger_sensing and exploration;
# the sensors' forward model (proximity_model.h) serves the simulator and finger_sensing.
proxfusion_add_library(proxfusion_robot_model
  SOURCES src/gripper_model.cpp src/proximity_model.cpp
  PUBLIC_LINK proxfusion_common
  PRIVATE_LINK proxfusion_proto)

proxfusion_add_library(proxfusion_transport
  SOURCES src/node.cpp src/fake_node.cpp src/convert.cpp src/validate.cpp src/goal_protocol.cpp src/leadership.cpp
  PUBLIC_LINK proxfusion_common proxfusion_idl)

proxfusion_add_library(proxfusion_dds
  SOURCES src/dds_node.cpp src/service_main.cpp
  PUBLIC_LINK proxfusion_transport proxfusion_proto
  PRIVATE_LINK fastrtps)

proxfusion_add_library(proxfusion_idlcodec
  SOURCES src/idl_schema.cpp src/cdr_codec.cpp)
string(REPLACE ";" ":" idl_dirs "${PROXFUSION_IDL_DIRS}")
target_compile_definitions(proxfusion_idlcodec PRIVATE PROXFUSION_IDL_DIRS="${idl_dirs}")

if(PROXFUSION_BUILD_TESTS)
  proxfusion_add_test(common_core_test
    SOURCES test/config_test.cpp test/executor_test.cpp test/geometry_test.cpp test/time_series_test.cpp
            test/diagnostics_test.cpp test/shm_cleanup_test.cpp test/durable_store_test.cpp
            test/proto_geometry_test.cpp test/pcd_header_test.cpp
    LINK proxfusion_common proxfusion_proto
    LABELS unit)
  proxfusion_add_test(mesh_test SOURCES test/mesh_test.cpp LINK proxfusion_mesh LABELS unit)
  proxfusion_add_test(robot_model_test SOURCES test/gripper_model_test.cpp test/proximity_model_test.cpp
    LINK proxfusion_robot_model proxfusion_proto LABELS unit)
  proxfusion_add_test(transport_test
    SOURCES test/fake_node_test.cpp test/validate_test.cpp test/convert_test.cpp test/goal_protocol_test.cpp
            test/leadership_test.cpp
    LINK proxfusion_transport
    LABELS unit)
  proxfusion_add_test(idlcodec_test
    SOURCES test/idl_schema_test.cpp test/cdr_codec_test.cpp
    LINK proxfusion_idlcodec proxfusion_dds
    LABELS unit)
endif()
