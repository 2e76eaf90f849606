# The whole system on the simulated robot, one container per service.
#   ./tools/compose-demo.sh                       everything: images, up, Table I, reports, down
#   ./tools/docker-images.sh                      the images only (base image, staging, build)
#   docker-compose -f deploy/docker-compose.yml up -d
# Written for docker-compose 1.29 (the Compose Specification: no `version:` key; depends_on with
# conditions) and Docker Engine 20.10; it works with `docker compose` v2 too. The images build
# from the staging folder tools/docker-images.sh fills (release binaries from the host build):
# run that script first, `docker-compose build` alone does not build the C++.
#
# Networking: the services share one network namespace and one IPC namespace, those of the `dds`
# container (like the containers of a Kubernetes pod): DDS inside sees one host, so shared memory
# works between services (and Fast DDS uses it: it only uses shared memory with participants of
# the same host, which it recognises by their IP addresses), and UDP goes over the project's
# bridge network `dds`, which is internal (no route off this machine). Other containers on that
# network are "other robots on the LAN" (multicast discovery over the bridge, UDP data) once
# multicast is let through: Docker's isolation rule for internal networks drops it on hosts with
# br_netfilter (tools/docker-multicast.sh allow <project>_dds; README "Containers").
# On a real robot, add docker-compose.host.yml (host network and IPC: the LAN sees the topics).
#
# DDS profile: PROXFUSION_DDS_PROFILE (default lan: shared memory + UDP multicast; loopback: UDP
# on 127.0.0.1 only; local: shared memory only), domain PROXFUSION_DOMAIN_ID (default 0).
# Restarts: every service but the coordinator (`on-failure`, below) is `restart: unless-stopped`,
# and the state survives in the `proxfusion-state` volume. A service killed hard (kill -9 of its
# process, or `docker kill` followed by `docker start`; see the note on docker kill in the
# README) comes back and is heard
# again with every profile: a participant using shared memory takes a participant id whose
# shared-memory ports no participant used before (common/src/dds_node.cpp), which avoids the Fast
# DDS 2.9 restart hazard. Measured: README, "Containers".
#
# Health: the image's HEALTHCHECK runs `proxfusion-probe health SERVICE --max-age 5`: the
# service's latest heartbeat, as heard over DDS by the health monitor (service `dds`), is at most
# 5 s old (the service's executor runs) and says OK or WARN (the service's verdict on its inputs);
# `depends_on` waits for health, not for start.
#
# Images: proxfusion/<service>:${PROXFUSION_IMAGE_TAG:-latest} (tools/docker-images.sh tags them so);
# a distinct tag keeps two checkouts on one engine from running each other's binaries.
#
# Scaling (README, "Scaling"): calibration, exploration and the coordinator scale as
# active/standby (one replica acts, the others wait; see their entries). robot_sim and
# finger_sensing are one instance each (the simulated robot and its finger board are devices).
# camera_capture,
# artag_extrinsics and perception form one chain per camera, configured by name (instance and
# topic names). Within a chain, `--scale perception=2` shares the frames between two perception
# replicas (more frames per second when one replica cannot keep up with the camera).

x-service: &service
  network_mode: "service:dds"
  ipc: "service:dds"
  restart: unless-stopped
  stop_grace_period: 10s
  environment: &environment
    PROXFUSION_DOMAIN_ID: "${PROXFUSION_DOMAIN_ID:-0}"
    PROXFUSION_DDS_PARTICIPANT_PROFILE: "${PROXFUSION_DDS_PROFILE:-lan}"
    PROXFUSION_HEALTH_DIR: /run/proxfusion/health
  volumes:
    - proxfusion-state:/var/lib/proxfusion
    - proxfusion-health:/run/proxfusion/health
    - "${PROXFUSION_SHARED_DATA_DIR:-../../shared/data}:/opt/proxfusion/shared-data:ro"

x-build: &build
  context: ../build/docker-context
  dockerfile: Dockerfile

services:
  # The namespaces the services share, and two helpers that live as long as the system:
  #  - the health monitor, one DDS participant that hears every service's heartbeat and keeps it
  #    in /run/proxfusion/health, where the health checks read it (a check that joined the domain
  #    itself every 5 s would wear out Fast DDS 2.9's shared-memory ports: tools/cli/cmd_health.cpp);
  #  - the janitor: every 5 s it frees the shared-memory segments (64 MiB each) that participants
  #    killed hard left in the shared /dev/shm (never the ports: see common/src/dds_node.cpp).
  # The services' restarts never restart it.
  dds:
    build: { <<: *build, target: cli }
    image: "proxfusion/cli:${PROXFUSION_IMAGE_TAG:-latest}"
    entrypoint:
      - sh
      - -c
      - >-
        (while :; do proxfusion-probe monitor --dir /run/proxfusion/health; sleep 1; done) &
        while :; do proxfusion-probe shm-clean >/dev/null; sleep 5; done
    init: true
    ipc: shareable
    restart: unless-stopped
    networks: [dds]
    environment: *environment
    volumes:
      - proxfusion-health:/run/proxfusion/health
    # /dev/shm of the shared IPC namespace: 64 MiB per participant (allocated when it starts).
    shm_size: "2gb"

  robot_sim:
    <<: *service
    build: { <<: *build, target: robot_sim }
    image: "proxfusion/robot_sim:${PROXFUSION_IMAGE_TAG:-latest}"
    depends_on: [dds]
  camera_capture:
    <<: *service
    build: { <<: *build, target: camera_capture }
    image: "proxfusion/camera_capture:${PROXFUSION_IMAGE_TAG:-latest}"
    depends_on:
      robot_sim: { condition: service_healthy }
  artag_extrinsics:
    <<: *service
    build: { <<: *build, target: artag_extrinsics }
    image: "proxfusion/artag_extrinsics:${PROXFUSION_IMAGE_TAG:-latest}"
    depends_on:
      camera_capture: { condition: service_healthy }
  # perception runs SHARED_STREAM: `--scale perception=2` gives two replicas that split the
  # camera's frames between them (each frame's objects come once, with one set of track ids).
  perception:
    <<: *service
    build: { <<: *build, target: perception }
    image: "proxfusion/perception:${PROXFUSION_IMAGE_TAG:-latest}"
    environment:
      <<: *environment
      PROXFUSION_REPLICATION: "${PROXFUSION_PERCEPTION_REPLICATION:-shared_stream}"
    depends_on:
      camera_capture: { condition: service_healthy }
  finger_sensing:
    <<: *service
    build: { <<: *build, target: finger_sensing }
    image: "proxfusion/finger_sensing:${PROXFUSION_IMAGE_TAG:-latest}"
    depends_on:
      robot_sim: { condition: service_healthy }
  # calibration and exploration run ACTIVE_STANDBY: `--scale calibration=2` gives one active
  # replica and a cold standby that takes over after a kill -9 of the active one (lease 1 s, then
  # it starts from the persisted state). A lone replica waits its claim delay (4 s) at each start.
  calibration:
    <<: *service
    build: { <<: *build, target: calibration }
    image: "proxfusion/calibration:${PROXFUSION_IMAGE_TAG:-latest}"
    environment:
      <<: *environment
      PROXFUSION_REPLICATION: "${PROXFUSION_CALIBRATION_REPLICATION:-active_standby}"
    depends_on: [dds]
  exploration:
    <<: *service
    build: { <<: *build, target: exploration }
    image: "proxfusion/exploration:${PROXFUSION_IMAGE_TAG:-latest}"
    environment:
      <<: *environment
      PROXFUSION_REPLICATION: "${PROXFUSION_EXPLORATION_REPLICATION:-active_standby}"
    depends_on:
      finger_sensing: { condition: service_healthy }
  coordinator:
    <<: *service
    build: { <<: *build, target: coordinator }
    image: "proxfusion/coordinator:${PROXFUSION_IMAGE_TAG:-latest}"
    # The experiment ends (exit 0, also with failed seeds: coordinator.compose.textproto) and is
    # not run again; a crash restarts it, and it resumes with the seed it was on from its
    # persisted progress. ACTIVE_STANDBY: `--scale coordinator=2` gives a cold standby that
    # resumes the job from that progress when the active one is killed, and, when the active one
    # exits because the job is done, finds the job's end in the state and exits 0 too (as does a
    # replica started later on the same volume: a new job needs `down -v`).
    restart: on-failure
    command: ["--override", "/opt/proxfusion/deploy/config/coordinator.compose.textproto"]
    # The experiments' knobs (tools/compose-demo.sh sets them; empty: the config's values):
    # Table II's trials per seed, its seeds ("1, 2"), its scene (mug, mug_dark), Table I and
    # Table II on/off, the occluded search on/off, its seeds ("1-20") and scenes.
    environment:
      <<: *environment
      PROXFUSION_REPLICATION: "${PROXFUSION_COORDINATOR_REPLICATION:-active_standby}"
      PROXFUSION_HANDLE_TRIALS: "${PROXFUSION_HANDLE_TRIALS:-}"
      PROXFUSION_HANDLE_SEEDS: "${PROXFUSION_HANDLE_SEEDS:-}"
      PROXFUSION_HANDLE_SCENE: "${PROXFUSION_HANDLE_SCENE:-}"
      PROXFUSION_TABLE1: "${PROXFUSION_TABLE1:-}"
      PROXFUSION_TABLE2: "${PROXFUSION_TABLE2:-}"
      PROXFUSION_OCCLUDED: "${PROXFUSION_OCCLUDED:-}"
      PROXFUSION_OCCLUDED_SEEDS: "${PROXFUSION_OCCLUDED_SEEDS:-}"
      PROXFUSION_OCCLUDED_SCENES: "${PROXFUSION_OCCLUDED_SCENES:-}"
    depends_on:
      calibration: { condition: service_healthy }
      exploration: { condition: service_healthy }
      perception: { condition: service_healthy }
      artag_extrinsics: { condition: service_healthy }

networks:
  dds:
    internal: true

volumes:
  proxfusion-state:
  # The monitor's heartbeat files: memory only.
  proxfusion-health:
    driver_opts: { type: tmpfs, device: tmpfs }
