# Overlay for networks without multicast: a Fast DDS discovery server (Debian's
# fast-discovery-server, image target discovery_server, built by tools/docker-images.sh) in the
# services' network namespace, and every service as its client (Fast DDS reads
# ROS_DISCOVERY_SERVER and turns the participant into a discovery client).
#   docker-compose -f deploy/docker-compose.yml -f deploy/docker-compose.discovery.yml up -d
# Peers elsewhere (another network, ROS 2 machines) set ROS_DISCOVERY_SERVER to an address of
# the `dds` container they can reach, port 11811; tools that list or echo what they have not
# subscribed to yet must be SUPER_CLIENTs (profile super_client, deploy/dds/profiles.xml).
# Written for docker-compose 1.29; run by tools/compose-discovery-test.sh (README "Containers").
x-client: &client
  environment:
    ROS_DISCOVERY_SERVER: "127.0.0.1:11811"

services:
  discovery_server:
    image: "proxfusion/discovery_server:${PROXFUSION_IMAGE_TAG:-latest}"
    network_mode: "service:dds"
    ipc: "service:dds"
    restart: unless-stopped
    depends_on: [dds]
  dds: *client  # the health monitor
  robot_sim: *client
  camera_capture: *client
  artag_extrinsics: *client
  perception: *client
  finger_sensing: *client
  calibration: *client
  exploration: *client
  coordinator: *client
