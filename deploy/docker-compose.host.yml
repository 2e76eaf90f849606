# Overlay for a real robot: every service on the host's network and IPC namespaces, as if it were
# a process on the host, so that DDS peers on the LAN (other robots, ROS 2 machines on the same
# domain) discover the services by multicast and see the topics (profile lan), and shared memory
# is shared with DDS processes on the host.
#   docker-compose -f deploy/docker-compose.yml -f deploy/docker-compose.host.yml up -d
# Not run on the development machine (its network must not see the LAN profile's multicast);
# the namespaces of the default file behave the same way inside the project's network.
x-host: &host
  network_mode: host
  ipc: host

services:
  # (the namespace holder `dds` still starts; nothing uses it)
  robot_sim: *host
  camera_capture: *host
  artag_extrinsics: *host
  perception: *host
  finger_sensing: *host
  calibration: *host
  exploration: *host
  coordinator: *host
