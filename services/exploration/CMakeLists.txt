# exploration: motion behaviours that use the fingers (Algorithm 1's find_object_centroid).
proxfusion_add_library(exploration_core
  SOURCES core/src/find_object_centroid.cpp core/src/behaviour.cpp core/src/handle_search.cpp
          core/src/grasp_and_turn.cpp core/src/region_search.cpp
  PUBLIC_INCLUDE "${CMAKE_CURRENT_SOURCE_DIR}/core/include"
  PUBLIC_LINK proxfusion_common proxfusion_robot_model
  PRIVATE_LINK proxfusion_proto)

if(PROXFUSION_BUILD_TESTS)
  # The behaviour against the simulator itself (no DDS): robot_sim_core is a test-only dependency.
  proxfusion_add_test(exploration_core_test SOURCES test/find_object_centroid_test.cpp test/handle_search_test.cpp
    test/grasp_and_turn_test.cpp test/region_search_test.cpp
    LINK exploration_core exploration_touch robot_sim_core proxfusion_proto LABELS unit TIMEOUT 300
    DEPENDS perception_models)
  # The many-seeds tuning run labels what it finds with the built model library.
  target_compile_definitions(exploration_core_test PRIVATE PERCEPTION_MODELS_FILE="${PERCEPTION_MODELS_FILE}")
endif()

# search_region's recognition from the fingers alone: perception's touch recognition over the
# model library, as the behaviour's TouchRecogniser (no DDS).
proxfusion_add_library(exploration_touch
  SOURCES adapter/src/touch_labels.cpp
  PUBLIC_INCLUDE "${CMAKE_CURRENT_SOURCE_DIR}/adapter/src"
  PUBLIC_LINK exploration_core proxfusion_common
  PRIVATE_LINK perception_core proxfusion_proto)

proxfusion_add_library(exploration_adapter
  SOURCES adapter/src/exploration_service.cpp
  PUBLIC_INCLUDE "${CMAKE_CURRENT_SOURCE_DIR}/adapter/include"
  PUBLIC_LINK exploration_core exploration_touch proxfusion_dds)
proxfusion_add_service(exploration SOURCES main.cpp LINK exploration_adapter)
if(PROXFUSION_BUILD_TESTS)
  proxfusion_add_test(exploration_service_test SOURCES test/exploration_service_test.cpp
    LINK exploration_adapter LABELS unit)
endif()
