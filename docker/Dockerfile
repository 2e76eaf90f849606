# One image per service, all built from this file: `docker build --target <service> ...`
# (deploy/docker-compose.yml builds every target). No registry is needed and nothing is installed
# during the build (the build needs no network):
#   - the base image, proxfusion/base:bookworm, is Debian 12 with the services' runtime
#     libraries, made on this machine by tools/docker-base.sh (debootstrap + docker import);
#   - the build context is the staging folder tools/docker-images.sh fills from the host's
#     release build (build/bin, the model library in build/share), deploy/ and idl/.
# Every image shares the runtime layers (configs, profiles, IDL, the proxfusion CLI used by the
# health checks) and adds its one executable.
# Works with the classic builder (docker-compose 1.29) and with BuildKit.

ARG BASE_IMAGE=proxfusion/base:bookworm
FROM ${BASE_IMAGE} AS runtime
COPY deploy /opt/proxfusion/deploy
COPY idl /opt/proxfusion/idl
COPY bin/proxfusion bin/proxfusion-probe /usr/local/bin/
# Persisted state (calibration, experiment progress) and reports live in a volume mounted at
# /var/lib/proxfusion; the shared data (YCB meshes, PCL clouds) is mounted read-only at
# /opt/proxfusion/shared-data by the compose file (only the mug and basket scenes need it).
ENV PROXFUSION_DDS_PROFILES=/opt/proxfusion/deploy/dds/profiles.xml \
    PROXFUSION_STATE_DIR=/var/lib/proxfusion \
    PROXFUSION_REPORT_DIR=/var/lib/proxfusion/reports \
    PROXFUSION_SHARED_DATA=/opt/proxfusion/shared-data \
    PROXFUSION_IDL_PATH=/opt/proxfusion/idl/ros2:/opt/proxfusion/idl/proxfusion
RUN mkdir -p /var/lib/proxfusion/reports /opt/proxfusion/shared-data
WORKDIR /var/lib/proxfusion

# The health check of every service: a heartbeat of the service over DDS (so DDS is up and
# the service's participant is heard), stamped at most 5 s ago (its executor is not wedged), whose
# health is OK or WARN (the service's own verdict on its inputs). The domain and profile come
# from the container's environment, as for the service. The check gives up after 8 s, before
# the engine's timeout would kill it (a killed participant leaves its shared memory behind).
# proxfusion-probe is `proxfusion health` without PCL, OpenCV and VTK: it starts in well under a
# second where `proxfusion` takes 10-20 s (tools/cli/probe_main.cpp). With PROXFUSION_HEALTH_DIR
# set (deploy/docker-compose.yml does) it reads the heartbeat the compose file's health monitor
# heard over DDS instead of joining the domain for every check.
FROM runtime AS robot_sim
COPY bin/robot_sim /usr/local/bin/
HEALTHCHECK --interval=5s --timeout=15s --start-period=60s --retries=5 CMD ["proxfusion-probe", "health", "robot_sim", "--max-age", "5", "--timeout", "8"]
ENTRYPOINT ["robot_sim", "--config", "/opt/proxfusion/deploy/config/robot_sim.textproto"]

FROM runtime AS camera_capture
COPY bin/camera_capture /usr/local/bin/
HEALTHCHECK --interval=5s --timeout=15s --start-period=60s --retries=5 CMD ["proxfusion-probe", "health", "camera_capture", "--max-age", "5", "--timeout", "8"]
ENTRYPOINT ["camera_capture", "--config", "/opt/proxfusion/deploy/config/camera_capture.textproto"]

FROM runtime AS artag_extrinsics
COPY bin/artag_extrinsics /usr/local/bin/
HEALTHCHECK --interval=5s --timeout=15s --start-period=60s --retries=5 CMD ["proxfusion-probe", "health", "artag_extrinsics", "--max-age", "5", "--timeout", "8"]
ENTRYPOINT ["artag_extrinsics", "--config", "/opt/proxfusion/deploy/config/artag_extrinsics.textproto"]

FROM runtime AS perception
COPY bin/perception /usr/local/bin/
# Where deploy/config/perception.textproto looks for the model library (../../build/share/...).
COPY share/proxfusion /opt/proxfusion/build/share/proxfusion
HEALTHCHECK --interval=5s --timeout=15s --start-period=60s --retries=5 CMD ["proxfusion-probe", "health", "perception", "--max-age", "5", "--timeout", "8"]
ENTRYPOINT ["perception", "--config", "/opt/proxfusion/deploy/config/perception.textproto"]

FROM runtime AS finger_sensing
COPY bin/finger_sensing /usr/local/bin/
HEALTHCHECK --interval=5s --timeout=15s --start-period=60s --retries=5 CMD ["proxfusion-probe", "health", "finger_sensing", "--max-age", "5", "--timeout", "8"]
ENTRYPOINT ["finger_sensing", "--config", "/opt/proxfusion/deploy/config/finger_sensing.textproto"]

FROM runtime AS calibration
COPY bin/calibration /usr/local/bin/
HEALTHCHECK --interval=5s --timeout=15s --start-period=60s --retries=5 CMD ["proxfusion-probe", "health", "calibration", "--max-age", "5", "--timeout", "8"]
ENTRYPOINT ["calibration", "--config", "/opt/proxfusion/deploy/config/calibration.textproto"]

FROM runtime AS exploration
COPY bin/exploration /usr/local/bin/
# search_region's touch recognition reads the same model library (deploy/config/exploration.textproto).
COPY share/proxfusion /opt/proxfusion/build/share/proxfusion
HEALTHCHECK --interval=5s --timeout=15s --start-period=60s --retries=5 CMD ["proxfusion-probe", "health", "exploration", "--max-age", "5", "--timeout", "8"]
ENTRYPOINT ["exploration", "--config", "/opt/proxfusion/deploy/config/exploration.textproto"]

FROM runtime AS coordinator
COPY bin/coordinator /usr/local/bin/
HEALTHCHECK --interval=5s --timeout=15s --start-period=60s --retries=5 CMD ["proxfusion-probe", "health", "coordinator", "--max-age", "5", "--timeout", "8"]
ENTRYPOINT ["coordinator", "--config", "/opt/proxfusion/deploy/config/coordinator.textproto"]

# The command line tools alone, e.g. a subscriber on another network:
#   docker run --rm --network NET proxfusion/cli echo rt/camera/color/camera_info --profile lan
FROM runtime AS cli
ENTRYPOINT ["proxfusion"]

# Fast DDS's discovery server (from Debian's fastdds-tools), for networks without multicast:
# deploy/docker-compose.discovery.yml.
FROM runtime AS discovery_server
COPY bin/fast-discovery-server /usr/local/bin/
ENTRYPOINT ["fast-discovery-server", "-i", "0", "-l", "0.0.0.0", "-p", "11811"]
