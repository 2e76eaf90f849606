# The live contract (DDS IDL -> fastddsgen) and the persisted/config contract (Protobuf -> protoc),
# both generated at build time into one library target each.

# ---------------------------------------------------------------------------- DDS IDL
set(PROXFUSION_IDL_FILES
  ros2/builtin_interfaces.idl
  ros2/std_msgs.idl
  ros2/geometry_msgs.idl
  ros2/sensor_msgs.idl
  ros2/tf2_msgs.idl
  proxfusion/proxfusion_robot.idl
  proxfusion/proxfusion_finger.idl
  proxfusion/proxfusion_camera.idl
  proxfusion/proxfusion_perception.idl
  proxfusion/proxfusion_behavior.idl
  proxfusion/proxfusion_system.idl)

set(idl_out "${CMAKE_BINARY_DIR}/generated/idl")
file(MAKE_DIRECTORY "${idl_out}")
set(idl_abs "")
set(idl_generated "")
foreach(idl ${PROXFUSION_IDL_FILES})
  get_filename_component(stem "${idl}" NAME_WE)
  list(APPEND idl_abs "${CMAKE_CURRENT_SOURCE_DIR}/${idl}")
  list(APPEND idl_generated "${idl_out}/${stem}.cxx" "${idl_out}/${stem}PubSubTypes.cxx")
endforeach()

add_custom_command(
  OUTPUT ${idl_generated}
  # -t: a temporary folder of this build's own (fastddsgen's default is shared by every build
  # on the machine, and concurrent builds collide in it).
  COMMAND "${CMAKE_COMMAND}" -E make_directory "${idl_out}/tmp"
  COMMAND "${FASTDDSGEN_EXECUTABLE}" -cs -typeros2 -replace -t "${idl_out}/tmp"
          -I "${CMAKE_CURRENT_SOURCE_DIR}/ros2" -I "${CMAKE_CURRENT_SOURCE_DIR}/proxfusion"
          -d "${idl_out}" ${idl_abs} > "${idl_out}/fastddsgen.log"
  DEPENDS ${idl_abs}
  COMMENT "fastddsgen: generating DDS types from ${CMAKE_CURRENT_SOURCE_DIR}"
  VERBATIM)

# Type registry: one TypeInfo per IDL struct, so the typed transport can create Fast DDS type
# support without DDS headers in the headers services include. Generated at configure time from
# the IDL files (re-run when they change).
include(ProxfusionTypeRegistry)
proxfusion_generate_type_registry(
  OUTPUT_DIR "${CMAKE_BINARY_DIR}/generated/idl_registry"
  IDL_FILES ${idl_abs}
  HEADER_VAR registry_header
  SOURCE_VAR registry_source)

add_library(proxfusion_idl STATIC ${idl_generated} ${registry_source} src/type_registry.cpp)
# Generated headers are included as system headers: the project's warnings are about its own code.
target_include_directories(proxfusion_idl SYSTEM PUBLIC "${idl_out}" "${CMAKE_BINARY_DIR}/generated/idl_registry")
target_include_directories(proxfusion_idl PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(proxfusion_idl PUBLIC fastcdr fastrtps)
set_target_properties(proxfusion_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)
# Generated code is not ours to warn about.
target_compile_options(proxfusion_idl PRIVATE -w)

# The IDL sources are also data: the schema-driven CDR codec (proxfusion echo, contract tests)
# reads them at run time from here.
set(PROXFUSION_IDL_DIRS "${CMAKE_CURRENT_SOURCE_DIR}/ros2;${CMAKE_CURRENT_SOURCE_DIR}/proxfusion"
    CACHE INTERNAL "IDL search path")

# ---------------------------------------------------------------------------- Protobuf
file(GLOB PROXFUSION_PROTO_FILES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/proto/*.proto")
set(proto_out "${CMAKE_BINARY_DIR}/generated/proto")
file(MAKE_DIRECTORY "${proto_out}")
set(proto_sources "")
foreach(proto ${PROXFUSION_PROTO_FILES})
  get_filename_component(stem "${proto}" NAME_WE)
  list(APPEND proto_sources "${proto_out}/${stem}.pb.cc")
  add_custom_command(
    OUTPUT "${proto_out}/${stem}.pb.cc" "${proto_out}/${stem}.pb.h"
    COMMAND protobuf::protoc --cpp_out "${proto_out}" -I "${CMAKE_CURRENT_SOURCE_DIR}/proto" "${proto}"
    DEPENDS "${proto}" protobuf::protoc
    COMMENT "protoc: ${stem}.proto"
    VERBATIM)
endforeach()
# Object library first, so a program that must register every schema (the shipped-config test)
# can link all objects, not only those a static archive would pull in.
add_library(proxfusion_proto_objects OBJECT ${proto_sources})
target_link_libraries(proxfusion_proto_objects PUBLIC protobuf::libprotobuf)
target_include_directories(proxfusion_proto_objects SYSTEM PUBLIC "${proto_out}")
set_target_properties(proxfusion_proto_objects PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(proxfusion_proto_objects PRIVATE -w)
add_library(proxfusion_proto STATIC $<TARGET_OBJECTS:proxfusion_proto_objects>)
target_link_libraries(proxfusion_proto PUBLIC protobuf::libprotobuf)
target_include_directories(proxfusion_proto SYSTEM PUBLIC "${proto_out}")
# Where the .proto files are, for tools that print schemas.
set(PROXFUSION_PROTO_DIR "${CMAKE_CURRENT_SOURCE_DIR}/proto" CACHE INTERNAL "Protobuf schema folder")
