# `proxfusion`, the user's front door. Commands of other issues add their sources here and link
# the core library they drive.
proxfusion_add_service(proxfusion
  SOURCES main.cpp cli_common.cpp cmd_topics.cpp cmd_echo.cpp
          cmd_build_models.cpp cmd_segment.cpp cmd_recognize.cpp
  LINK proxfusion_dds proxfusion_idlcodec perception_core)
target_compile_definitions(proxfusion PRIVATE
  PROXFUSION_DEFAULT_PROFILES_FILE="${PROXFUSION_SOURCE_DIR}/deploy/dds/profiles.xml"
  PROXFUSION_DEFAULT_MODEL_SPEC="${PROXFUSION_SOURCE_DIR}/deploy/config/perception_models.textproto"
  PROXFUSION_DEFAULT_MODEL_LIBRARY="${PERCEPTION_MODELS_FILE}")
