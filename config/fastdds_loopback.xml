<?xml version="1.0" encoding="UTF-8" ?>
<!--
  ParetoLane loopback-only Fast DDS profile.
  Every DDS socket binds to 127.0.0.1 and discovery is unicast to 127.0.0.1 only:
  no multicast, no traffic on any other interface. scripts/env.sh points
  FASTRTPS_DEFAULT_PROFILES_FILE (and FASTDDS_DEFAULT_PROFILES_FILE) here.
  On a real network (RSU and vehicles on different hosts) run with
  PARETOLANE_DDS_PROFILE=off, or point the variables at your own profile.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>paretolane_udp_loopback</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
      <!-- discovery announcements go to the metatraffic ports of participant ids
           0..31 on 127.0.0.1: enough for every node and tool of one run -->
      <maxInitialPeersRange>32</maxInitialPeersRange>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>paretolane_shm</transport_id>
      <type>SHM</type>
    </transport_descriptor>
  </transport_descriptors>

  <participant profile_name="paretolane_loopback" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>paretolane_udp_loopback</transport_id>
        <transport_id>paretolane_shm</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
        <discovery_config>
          <!-- participants announce themselves every 0.5 s instead of 3 s: the simulator,
               which joins the graph last, waited 2.5 s in most runs to be matched by the
               others' subscriptions (about 0 s with this); negligible traffic on loopback -->
          <leaseAnnouncement>
            <sec>0</sec>
            <nanosec>500000000</nanosec>
          </leaseAnnouncement>
        </discovery_config>
        <metatrafficUnicastLocatorList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </metatrafficUnicastLocatorList>
        <initialPeersList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </initialPeersList>
      </builtin>
      <defaultUnicastLocatorList>
        <locator>
          <udpv4>
            <address>127.0.0.1</address>
          </udpv4>
        </locator>
      </defaultUnicastLocatorList>
    </rtps>
  </participant>

  <!-- reliable writers announce every 100 ms instead of Fast DDS's 3 s, so that a
       node waiting at exit for its last messages to be acknowledged (the simulator)
       does not wait up to a heartbeat period on the loopback -->
  <data_writer profile_name="paretolane_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>100000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
