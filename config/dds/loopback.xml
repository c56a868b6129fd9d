<?xml version="1.0" encoding="UTF-8" ?>
<!--
  iwm single-host profile: tests, CI and the demo. No DDS traffic leaves this machine:
  shared memory between local processes, UDPv4 bound to 127.0.0.1 only (for tools that do not
  speak Fast DDS shared memory, such as Cyclone DDS), discovery by unicast initial peers on
  127.0.0.1 (loopback has no multicast). Multi-host profiles live in deploy/ (see docs/deploy.md).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>iwm_shm</transport_id>
        <type>SHM</type>
        <!-- A 848x480 xyzrgb cloud is 6.5 MB: room for a few in flight. -->
        <segment_size>33554432</segment_size>
        <port_queue_capacity>512</port_queue_capacity>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>iwm_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <!-- Initial peers without a port probe this many participant ids per domain. -->
        <maxInitialPeersRange>40</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="iwm_participant">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>iwm_shm</transport_id>
          <transport_id>iwm_udp_loopback</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>2</sec></leaseAnnouncement>
            <initialAnnouncements>
              <count>5</count>
              <period><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
          <initialPeersList>
            <locator>
              <udpv4><address>127.0.0.1</address></udpv4>
            </locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>

    <!-- The scheduler moves only small samples, so it talks UDP on loopback, not shared memory.
         A scheduler restarted after a SIGKILL once matched nothing for 60 s (2 of ~8 restarts
         here): Fast DDS 2.9.1 does not always reconnect the shared-memory port a killed
         participant held (TOOLCHAIN.md). The other services keep SHM for the clouds. -->
    <participant profile_name="iwm_participant.iwm_scheduler">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>iwm_udp_loopback</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>2</sec></leaseAnnouncement>
            <initialAnnouncements>
              <count>5</count>
              <period><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
          <initialPeersList>
            <locator>
              <udpv4><address>127.0.0.1</address></udpv4>
            </locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>

    <!-- The dashboard too (small samples only): without shared memory it also leaves out the
         32 MB segment every SHM participant maps (its resident memory, docs/BENCHMARKS.md). -->
    <participant profile_name="iwm_participant.iwm_dashboard">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>iwm_udp_loopback</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>2</sec></leaseAnnouncement>
            <initialAnnouncements>
              <count>5</count>
              <period><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
          <initialPeersList>
            <locator>
              <udpv4><address>127.0.0.1</address></udpv4>
            </locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>

  </profiles>
</dds>
