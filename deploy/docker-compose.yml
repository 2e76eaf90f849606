# The whole system on the simulated robot, one container per service.
#   docker compose -f deploy/docker-compose.yml up --build
# Host networking and IPC: DDS discovers by multicast on the host's network (other robots and
# ROS 2 machines on the LAN see the topics; profile "lan") and processes on one host exchange
# samples through shared memory. For networks without multicast see
# docker-compose.discovery.yml. Scale a camera chain by adding services with their own config
# (camera id and topic names); restart one service with `docker compose restart calibration`:
# state persists in the `proxfusion-state` volume. The shared data folder (YCB meshes, PCL clouds)
# is taken from ../shared/data beside the repository (PROXFUSION_SHARED_DATA overrides it) and
# built into the images. Needs Docker Compose 2.17+ (build contexts).
# Restarts: after a crash (measured; a clean restart was not tested), Fast DDS 2.9's shared
# memory can keep the restarted service from hearing the services that publish to it (see the
# README, "Bad input and faults"): restart those too, or run without shared memory with
# PROXFUSION_DDS_PROFILE=loopback (one host, UDP only; nothing reaches other machines).
x-service: &service
  network_mode: host
  ipc: host
  restart: unless-stopped
  environment:
    PROXFUSION_DOMAIN_ID: "${PROXFUSION_DOMAIN_ID:-0}"
    PROXFUSION_DDS_PARTICIPANT_PROFILE: "${PROXFUSION_DDS_PROFILE:-lan}"
  volumes:
    - proxfusion-state:/var/lib/proxfusion

services:
  robot_sim:
    <<: *service
    build: { context: .., dockerfile: docker/Dockerfile, additional_contexts: { shared: "${PROXFUSION_SHARED_DATA:-../../shared/data}" }, target: robot_sim }
    image: proxfusion/robot_sim
  camera_capture:
    <<: *service
    build: { context: .., dockerfile: docker/Dockerfile, additional_contexts: { shared: "${PROXFUSION_SHARED_DATA:-../../shared/data}" }, target: camera_capture }
    image: proxfusion/camera_capture
  artag_extrinsics:
    <<: *service
    build: { context: .., dockerfile: docker/Dockerfile, additional_contexts: { shared: "${PROXFUSION_SHARED_DATA:-../../shared/data}" }, target: artag_extrinsics }
    image: proxfusion/artag_extrinsics
  perception:
    <<: *service
    build: { context: .., dockerfile: docker/Dockerfile, additional_contexts: { shared: "${PROXFUSION_SHARED_DATA:-../../shared/data}" }, target: perception }
    image: proxfusion/perception
  finger_sensing:
    <<: *service
    build: { context: .., dockerfile: docker/Dockerfile, additional_contexts: { shared: "${PROXFUSION_SHARED_DATA:-../../shared/data}" }, target: finger_sensing }
    image: proxfusion/finger_sensing
  calibration:
    <<: *service
    build: { context: .., dockerfile: docker/Dockerfile, additional_contexts: { shared: "${PROXFUSION_SHARED_DATA:-../../shared/data}" }, target: calibration }
    image: proxfusion/calibration
  exploration:
    <<: *service
    build: { context: .., dockerfile: docker/Dockerfile, additional_contexts: { shared: "${PROXFUSION_SHARED_DATA:-../../shared/data}" }, target: exploration }
    image: proxfusion/exploration
  coordinator:
    <<: *service
    build: { context: .., dockerfile: docker/Dockerfile, additional_contexts: { shared: "${PROXFUSION_SHARED_DATA:-../../shared/data}" }, target: coordinator }
    image: proxfusion/coordinator
    # The experiment ends; do not run it again in a loop.
    restart: on-failure
    depends_on: [robot_sim, camera_capture, artag_extrinsics, perception, finger_sensing, calibration, exploration]

volumes:
  proxfusion-state:
