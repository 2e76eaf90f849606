# `proxfusion`, the user's front door. Commands of other issues add their sources here and link
# the core library they drive.
proxfusion_add_service(proxfusion
  SOURCES main.cpp cli_common.cpp cmd_topics.cpp cmd_echo.cpp cmd_finger_calibrate.cpp
  LINK proxfusion_dds proxfusion_idlcodec finger_sensing_core)
target_compile_definitions(proxfusion PRIVATE
  PROXFUSION_DEFAULT_PROFILES_FILE="${PROXFUSION_SOURCE_DIR}/deploy/dds/profiles.xml")
