# syntax=docker/dockerfile:1
# One image per service, all built from this file: `docker build --target <service> ...`
# (deploy/docker-compose.yml builds every target). The build stage installs what
# tools/setup.sh installs and builds the release binaries; each service image is the runtime
# libraries plus its one executable, the shipped configs and the DDS profiles.

FROM debian:12 AS build
WORKDIR /src/proxfusion
COPY tools/setup.sh tools/setup.sh
RUN ./tools/setup.sh
COPY . .
# The shared data (YCB meshes, PCL clouds) sits beside the repository, as in a checkout; the
# compose file passes it as the build context named "shared".
COPY --from=shared . /src/shared/data
RUN cmake -S . -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DPROXFUSION_BUILD_TESTS=OFF -DPROXFUSION_BUILD_BENCHMARKS=OFF \
      -DPROXFUSION_SHARED_DATA_DIR=/src/shared/data \
 && cmake --build /build --parallel

FROM debian:12 AS runtime
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libfastrtps2.9 libfastcdr1 libprotobuf32 libapriltag3 libopenni2-0 fastdds-tools \
      libpcl-common1.13 libpcl-io1.13 libpcl-kdtree1.13 libpcl-search1.13 libpcl-filters1.13 \
      libpcl-features1.13 libpcl-sample-consensus1.13 libpcl-segmentation1.13 \
      libpcl-recognition1.13 libpcl-registration1.13 libpcl-octree1.13 \
      libopencv-core406 libopencv-imgproc406 libopencv-imgcodecs406 libopencv-calib3d406 \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/proxfusion/deploy /opt/proxfusion/deploy
COPY --from=build /src/proxfusion/idl /opt/proxfusion/idl
COPY --from=build /src/shared/data /opt/proxfusion/shared-data
COPY --from=build /build/bin/proxfusion /usr/local/bin/proxfusion
# Persisted state (calibration, experiment progress) lives in a volume mounted here; the YCB
# meshes and other shared data in /opt/proxfusion/shared-data (see deploy/docker-compose.yml).
ENV PROXFUSION_DDS_PROFILES=/opt/proxfusion/deploy/dds/profiles.xml \
    PROXFUSION_STATE_DIR=/var/lib/proxfusion \
    PROXFUSION_REPORT_DIR=/var/lib/proxfusion/reports \
    PROXFUSION_SHARED_DATA=/opt/proxfusion/shared-data \
    PROXFUSION_IDL_PATH=/opt/proxfusion/idl/ros2:/opt/proxfusion/idl/proxfusion
WORKDIR /var/lib/proxfusion
VOLUME /var/lib/proxfusion

FROM runtime AS robot_sim
COPY --from=build /build/bin/robot_sim /usr/local/bin/
HEALTHCHECK --interval=10s --timeout=8s --start-period=10s CMD ["proxfusion", "health", "robot_sim"]
ENTRYPOINT ["robot_sim", "--config", "/opt/proxfusion/deploy/config/robot_sim.textproto"]

FROM runtime AS camera_capture
COPY --from=build /build/bin/camera_capture /usr/local/bin/
HEALTHCHECK --interval=10s --timeout=8s --start-period=10s CMD ["proxfusion", "health", "camera_capture"]
ENTRYPOINT ["camera_capture", "--config", "/opt/proxfusion/deploy/config/camera_capture.textproto"]

FROM runtime AS artag_extrinsics
COPY --from=build /build/bin/artag_extrinsics /usr/local/bin/
HEALTHCHECK --interval=10s --timeout=8s --start-period=10s CMD ["proxfusion", "health", "artag_extrinsics"]
ENTRYPOINT ["artag_extrinsics", "--config", "/opt/proxfusion/deploy/config/artag_extrinsics.textproto"]

FROM runtime AS perception
COPY --from=build /build/bin/perception /usr/local/bin/
# Where deploy/config/perception.textproto looks for the model library (../../build/share/...).
COPY --from=build /build/share/proxfusion /opt/proxfusion/build/share/proxfusion
HEALTHCHECK --interval=10s --timeout=8s --start-period=20s CMD ["proxfusion", "health", "perception"]
ENTRYPOINT ["perception", "--config", "/opt/proxfusion/deploy/config/perception.textproto"]

FROM runtime AS finger_sensing
COPY --from=build /build/bin/finger_sensing /usr/local/bin/
HEALTHCHECK --interval=10s --timeout=8s --start-period=10s CMD ["proxfusion", "health", "finger_sensing"]
ENTRYPOINT ["finger_sensing", "--config", "/opt/proxfusion/deploy/config/finger_sensing.textproto"]

FROM runtime AS calibration
COPY --from=build /build/bin/calibration /usr/local/bin/
HEALTHCHECK --interval=10s --timeout=8s --start-period=10s CMD ["proxfusion", "health", "calibration"]
ENTRYPOINT ["calibration", "--config", "/opt/proxfusion/deploy/config/calibration.textproto"]

FROM runtime AS exploration
COPY --from=build /build/bin/exploration /usr/local/bin/
HEALTHCHECK --interval=10s --timeout=8s --start-period=10s CMD ["proxfusion", "health", "exploration"]
ENTRYPOINT ["exploration", "--config", "/opt/proxfusion/deploy/config/exploration.textproto"]

FROM runtime AS coordinator
COPY --from=build /build/bin/coordinator /usr/local/bin/
HEALTHCHECK --interval=10s --timeout=8s --start-period=10s CMD ["proxfusion", "health", "coordinator"]
ENTRYPOINT ["coordinator", "--config", "/opt/proxfusion/deploy/config/coordinator.textproto"]

# The command line tools alone, e.g. `docker run --net host proxfusion-cli topics --profile lan`.
FROM runtime AS cli
ENTRYPOINT ["proxfusion"]
