<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profiles of proxfusion. Services pick a participant profile by name
  (config: service.dds.participant_profile, or PROXFUSION_DDS_PARTICIPANT_PROFILE) and an
  endpoint profile per topic by the names in common/include/proxfusion/transport/qos.h.

  Participant profiles
    lan        default: shared memory between processes on one host, UDPv4 (multicast discovery)
               to everything else on the LAN, so ROS 2 machines on the same domain see the topics.
    loopback   one machine, nothing leaves it: UDPv4 on 127.0.0.1 only (integration tests, the
               demo); peers configured like ROS 2 with ROS_LOCALHOST_ONLY=1 see the topics.
               No shared memory, on purpose: in Fast DDS 2.9 (Debian 12) a participant killed
               hard leaves its shared-memory port behind, a restarted one takes the same port
               number, finds it dead and recreates it, and peers that had the old one open keep
               writing into it: the restarted service silently hears nothing from them (about
               one restart in three in scene_calibration_test; fixed upstream by Fast DDS PR
               3639, not in 2.9.1). Large samples need socket buffers of 4 MiB
               (net.core.rmem_max; tools/setup.sh raises it).
    Shared memory (lan, local) is faster for clouds. The restart hazard is avoided by the
    services themselves: common/src/dds_node.cpp gives a participant with shared memory a
    participant id whose ports no participant had before (README, "Containers").
    local      one machine, shared memory only, whole clouds in one message (no 64 KB
               fragments): the lowest latency for large samples, invisible to UDP-only peers.
    Discovery server: for networks without multicast, keep "lan" and set
    ROS_DISCOVERY_SERVER=<host>:11811 (Fast DDS turns the participant into a discovery client);
    deploy/docker-compose.discovery.yml shows it.

  Large data (640x480 XYZRGB clouds are ~4.9 MB): the shared-memory segment holds several
  clouds in flight, and large-sample topics use DYNAMIC_REUSABLE history memory so that no
  writer preallocates for the largest possible sample. Figures: tools/bench, README "Performance".
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>proxfusion_shm</transport_id>
        <type>SHM</type>
        <!-- 64 MiB: room for ~12 clouds in flight; pages are only used when touched. -->
        <segment_size>67108864</segment_size>
        <port_queue_capacity>1024</port_queue_capacity>
      </transport_descriptor>
      <!-- Shared memory that carries whole clouds in one message: only usable where shared
           memory is the participant's only transport (Fast DDS fragments to the smallest
           max message size of a participant's transports, 64 KB as soon as UDP is present). -->
      <transport_descriptor>
        <transport_id>proxfusion_shm_large_messages</transport_id>
        <type>SHM</type>
        <segment_size>67108864</segment_size>
        <maxMessageSize>16777216</maxMessageSize>
        <port_queue_capacity>1024</port_queue_capacity>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>proxfusion_udp</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>proxfusion_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
        <!-- Initial peers on 127.0.0.1 are probed for this many participants per host. -->
        <maxInitialPeersRange>64</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="lan">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>proxfusion_shm</transport_id>
          <transport_id>proxfusion_udp</transport_id>
        </userTransports>
      </rtps>
    </participant>

    <participant profile_name="local">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>proxfusion_shm_large_messages</transport_id>
        </userTransports>
      </rtps>
    </participant>

    <participant profile_name="loopback">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>proxfusion_udp_loopback</transport_id>
        </userTransports>
        <builtin>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>

    <!-- A tool (proxfusion topics / echo) on a network without multicast, through the discovery
         server of deploy/docker-compose.discovery.yml: SUPER_CLIENT, i.e. it is told about
         every participant and endpoint the server knows. A plain client (what ROS_DISCOVERY_SERVER
         makes of a participant) only hears of the endpoints that match its own, so `topics` and
         `echo`, which wait to see a writer before they create a reader, never see one. Fast DDS
         2.9 has no ROS_SUPER_CLIENT variable: the server's address is written here, 127.0.0.1
         (inside the `dds` container's namespace); elsewhere use a copy with the address of the
         `dds` container (tools/compose-discovery-test.sh makes one with sed). Server id 0:
         prefix 44.53.00.5f.45.50.52.4f.53.49.4d.41, port 11811 (fast-discovery-server -i 0). -->
    <participant profile_name="super_client">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>proxfusion_udp</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SUPER_CLIENT</discoveryProtocol>
            <discoveryServersList>
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  <locator><udpv4><address>127.0.0.1</address><port>11811</port></udpv4></locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- ===================================================================== endpoints -->
    <!-- sensor: small samples at ~100 Hz; the latest matter, a lost one does not. -->
    <data_writer profile_name="sensor">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>50</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="sensor">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>50</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <!-- sensor_large: images and point clouds. -->
    <data_writer profile_name="sensor_large">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="sensor_large">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_reader>

    <!-- frames: the plain camera frame (PlainRgbdFrame, 1.5 MB) between processes on one host.
         Data-sharing (AUTOMATIC: used with every reader on this host, the transports for the
         others) needs a bounded, unkeyed type and a preallocated writer history; its pool, in
         /dev/shm, is max_samples + extra_samples frames (12 MB). Best effort, keep last 2: a
         reader that falls behind gets the newest frames. A sample a reader has not taken yet is
         not reused, so the extra samples keep a slow or dead reader (until its lease ends) from
         blocking the camera; a write that finds no free sample waits at most max_blocking_time
         (1 ms), then that frame is not sent. Readers keep at most the writer's depth. -->
    <data_writer profile_name="frames">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>4</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>4</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
          <extra_samples>4</extra_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>BEST_EFFORT</kind>
          <max_blocking_time><sec>0</sec><nanosec>1000000</nanosec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="frames">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>4</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>4</max_samples_per_instance>
          <allocated_samples>2</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- frames_network: the same with data-sharing off, i.e. the path a reader on another host
         (or one that cannot map the writer's pool) gets: the transports. For measuring that
         fallback on one host (tools/bench: dds_pointcloud_bench --frame-qos frames_network). -->
    <data_writer profile_name="frames_network">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>4</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>4</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
          <extra_samples>4</extra_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>BEST_EFFORT</kind>
          <max_blocking_time><sec>0</sec><nanosec>1000000</nanosec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="frames_network">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>4</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>4</max_samples_per_instance>
          <allocated_samples>2</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- state: arm and gripper state; every sample matters (a completed motion is one sample). -->
    <data_writer profile_name="state">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>200</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
    <data_reader profile_name="state">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>200</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <!-- command: commands, goals, feedback, results, requests and replies. -->
    <data_writer profile_name="command">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>100</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
    <data_reader profile_name="command">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>100</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <!-- latched: last value for late joiners (extrinsics, calibration, diagnostics, truth). -->
    <data_writer profile_name="latched">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>200000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
    <data_reader profile_name="latched">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>

    <data_writer profile_name="latched_large">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>200000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="latched_large">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_reader>
  </profiles>
</dds>
