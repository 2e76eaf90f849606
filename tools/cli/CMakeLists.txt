# `proxfusion`, the user's front door. Commands of other issues add their sources here and link
# the core library they drive.
proxfusion_add_service(proxfusion
  SOURCES main.cpp cli_common.cpp cmd_topics.cpp cmd_echo.cpp cmd_sim_render.cpp cmd_health.cpp cmd_arm.cpp
          cmd_detect_tags.cpp cmd_finger_calibrate.cpp cmd_sim_finger_samples.cpp
          cmd_build_models.cpp cmd_segment.cpp cmd_recognize.cpp cmd_shm_clean.cpp
  LINK proxfusion_dds proxfusion_idlcodec robot_sim_core proxfusion_robot_model artag_extrinsics_core camera_capture_core
       finger_sensing_core perception_core proxfusion_proto opencv_imgcodecs)
target_compile_definitions(proxfusion PRIVATE
  PROXFUSION_SOURCE_DIR="${PROXFUSION_SOURCE_DIR}"
  PROXFUSION_DEFAULT_PROFILES_FILE="${PROXFUSION_SOURCE_DIR}/deploy/dds/profiles.xml"
  PROXFUSION_DEFAULT_MODEL_SPEC="${PROXFUSION_SOURCE_DIR}/deploy/config/perception_models.textproto"
  PROXFUSION_DEFAULT_MODEL_LIBRARY="${PERCEPTION_MODELS_FILE}"
  PROXFUSION_DEFAULT_SHARED_DATA_DIR="${PROXFUSION_SHARED_DATA_DIR}")

# Health checks and the shared-memory janitor of the containers, without PCL/OpenCV/VTK
# (probe_main.cpp says why).
proxfusion_add_service(proxfusion-probe
  SOURCES probe_main.cpp cli_common.cpp cmd_health.cpp cmd_shm_clean.cpp
  LINK proxfusion_dds)
target_compile_definitions(proxfusion-probe PRIVATE
  PROXFUSION_DEFAULT_PROFILES_FILE="${PROXFUSION_SOURCE_DIR}/deploy/dds/profiles.xml")
