# A second camera chain beside the first: camera_capture, artag_extrinsics and perception as
# instance "cam1", every topic under rt/cam1/ (deploy/config/cam1/*.textproto, merged over the
# shipped configs with --override). A chain is made by configuration, not by `--scale`: each
# camera has its own intrinsics, tag view and extrinsics.
#   docker-compose -f deploy/docker-compose.yml -f deploy/docker-compose.second-camera.yml up -d
#   tools/compose-cameras-test.sh     both chains up, every cam1 topic read, compared with camera's
# On the simulated robot (one simulated camera) cam1 reads the same simulated frames as the first
# chain; on a robot, set cam1's source (openni2.device_uri, or a ROS 2 driver's topics) in
# deploy/config/cam1/camera_capture.textproto. The coordinator and calibration use the first
# chain; cam1's perception uses its AR-tag extrinsics (no calibration instance corrects them).

x-chain-service: &chain
  network_mode: "service:dds"
  ipc: "service:dds"
  restart: unless-stopped
  stop_grace_period: 10s
  environment:
    PROXFUSION_DOMAIN_ID: "${PROXFUSION_DOMAIN_ID:-0}"
    PROXFUSION_DDS_PARTICIPANT_PROFILE: "${PROXFUSION_DDS_PROFILE:-lan}"
    PROXFUSION_HEALTH_DIR: /run/proxfusion/health
  volumes:
    - proxfusion-state:/var/lib/proxfusion
    - proxfusion-health:/run/proxfusion/health
    - "${PROXFUSION_SHARED_DATA_DIR:-../../shared/data}:/opt/proxfusion/shared-data:ro"

services:
  camera_capture_cam1:
    <<: *chain
    image: "proxfusion/camera_capture:${PROXFUSION_IMAGE_TAG:-latest}"
    command: ["--override", "/opt/proxfusion/deploy/config/cam1/camera_capture.textproto"]
    # The image's health check asks for the default instance; this one is cam1's.
    healthcheck:
      test: ["CMD", "proxfusion-probe", "health", "camera_capture", "--instance", "cam1", "--max-age", "5", "--timeout", "8"]
      interval: 5s
      timeout: 15s
      start_period: 60s
      retries: 5
    depends_on:
      robot_sim: { condition: service_healthy }
  artag_extrinsics_cam1:
    <<: *chain
    image: "proxfusion/artag_extrinsics:${PROXFUSION_IMAGE_TAG:-latest}"
    command: ["--override", "/opt/proxfusion/deploy/config/cam1/artag_extrinsics.textproto"]
    healthcheck:
      test: ["CMD", "proxfusion-probe", "health", "artag_extrinsics", "--instance", "cam1", "--max-age", "5", "--timeout", "8"]
      interval: 5s
      timeout: 15s
      start_period: 60s
      retries: 5
    depends_on:
      camera_capture_cam1: { condition: service_healthy }
  perception_cam1:
    <<: *chain
    image: "proxfusion/perception:${PROXFUSION_IMAGE_TAG:-latest}"
    command: ["--override", "/opt/proxfusion/deploy/config/cam1/perception.textproto"]
    healthcheck:
      test: ["CMD", "proxfusion-probe", "health", "perception", "--instance", "cam1", "--max-age", "5", "--timeout", "8"]
      interval: 5s
      timeout: 15s
      start_period: 60s
      retries: 5
    depends_on:
      camera_capture_cam1: { condition: service_healthy }
