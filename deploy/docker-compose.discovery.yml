# Overlay for networks without multicast (container bridges, clusters): a Fast DDS discovery
# server, and every service as its client (Fast DDS reads ROS_DISCOVERY_SERVER).
#   docker compose -f deploy/docker-compose.yml -f deploy/docker-compose.discovery.yml up --build
# Peers outside the compose project (ROS 2 machines) set ROS_DISCOVERY_SERVER to the same
# address to see the topics.
x-client: &client
  environment:
    ROS_DISCOVERY_SERVER: "${PROXFUSION_DISCOVERY_SERVER:-127.0.0.1:11811}"
    PROXFUSION_DDS_PARTICIPANT_PROFILE: "lan"

services:
  discovery_server:
    image: proxfusion/robot_sim
    network_mode: host
    restart: unless-stopped
    # fastdds (the Fast DDS CLI) runs a server with id 0 on UDP port 11811.
    entrypoint: ["fastdds", "discovery", "--server-id", "0", "--port", "11811"]
  robot_sim: *client
  camera_capture: *client
  artag_extrinsics: *client
  perception: *client
  finger_sensing: *client
  calibration: *client
  exploration: *client
  coordinator: *client
