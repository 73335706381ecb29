<?xml version="1.0" encoding="UTF-8"?>
<!--
  Quell's DDS QoS (contract C6), for Fast DDS 2.9. `quell serve` and quell-controller load
  this file (flag dds-qos) and create their participant from a participant profile (flag
  dds-profile, default quell_loopback) and every reader and writer from the endpoint profiles
  below, chosen by topic.

  quell_loopback (default): shared memory plus UDPv4 bound to 127.0.0.1 only, unicast
  discovery to 127.0.0.1: no packet leaves the machine. Used by the tests and the demo.

  quell_network: for a controller on another host. Builtin transports (UDPv4 on all
  interfaces, multicast discovery, shared memory between local processes). To restrict it to
  one interface, add that address in an interfaceWhiteList as in quell_udp_loopback; across
  networks without multicast, list the peers' addresses in initialPeersList. Run the service
  with a token-protected REST API when it is reachable from the network, and DDS Security on
  both sides: the flag dds-security DIR (quell serve, quell-controller) adds authentication,
  access control and encryption to whichever profile is chosen (DIR holds the files of one
  identity: proto/security/make_identities.sh makes throwaway ones, and
  proto/security/governance.xml is the domain's governance).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>quell_shm</transport_id>
        <type>SHM</type>
        <!-- Results of long jobs are megabytes: room for several in flight. -->
        <segment_size>4194304</segment_size>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>quell_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <!-- Unicast discovery probes this many participant ports per peer: the default (4)
             leaves the sixth participant on a host unmatched. -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="quell_loopback">
      <rtps>
        <name>quell</name>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>quell_shm</transport_id>
          <transport_id>quell_udp_loopback</transport_id>
        </userTransports>
        <builtin>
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
      </rtps>
    </participant>

    <participant profile_name="quell_network">
      <rtps>
        <name>quell</name>
        <useBuiltinTransports>true</useBuiltinTransports>
      </rtps>
    </participant>

    <!-- Requests, results, trajectory and command segments, measurements and their refusals
         (quell/measurements, quell/measurement_status): nothing may be dropped. -->
    <data_writer profile_name="quell_keep_all">
      <!-- A lost fragment of a segment is repaired within a heartbeat: 100 ms, not 3 s. -->
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
      <topic>
        <historyQos>
          <kind>KEEP_ALL</kind>
        </historyQos>
        <!-- Every request and stream is an instance (its key): no cap on instances (the
             default is 10) or samples (0 = unlimited); acknowledged samples are released. -->
        <resourceLimitsQos>
          <max_samples>0</max_samples>
          <max_instances>0</max_instances>
          <max_samples_per_instance>0</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
      </qos>
    </data_writer>
    <data_reader profile_name="quell_keep_all">
      <!-- A reader sends its first ACKNACK to a newly matched writer after 1 ms, not 70 ms:
           until the writer answers, a sample it wrote after others (the service's command
           writer serves every controller) waits for the earlier sequence numbers, and a new
           controller's first command segment came 60-70 ms late. -->
      <times>
        <initialAcknackDelay>
          <sec>0</sec>
          <nanosec>1000000</nanosec>
        </initialAcknackDelay>
      </times>
      <topic>
        <historyQos>
          <kind>KEEP_ALL</kind>
        </historyQos>
        <!-- Every request and stream is an instance (its key): no cap on instances (the
             default is 10) or samples (0 = unlimited); acknowledged samples are released. -->
        <resourceLimitsQos>
          <max_samples>0</max_samples>
          <max_instances>0</max_instances>
          <max_samples_per_instance>0</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
      </qos>
    </data_reader>

    <!-- Plants: the latest model of each plant_id, also for a service that starts later. -->
    <data_writer profile_name="quell_plants">
      <!-- Heartbeats every 100 ms (default 3 s): a controller waiting for the service's
           acknowledgement of a plant gets it at once. -->
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>0</max_samples>
          <max_instances>0</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
    </data_writer>
    <data_reader profile_name="quell_plants">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>0</max_samples>
          <max_instances>0</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
    </data_reader>
  </profiles>
</dds>
