<?xml version="1.0" encoding="UTF-8" ?>
<!-- dmu-agents across hosts without multicast (a remote operator, agents on other machines):
     each process sends its discovery announcements to the hosts listed as initial peers.
     Copy this file, list the addresses of EVERY host of the session (this one included, or
     127.0.0.1), and give the same file to every process of the session:
       DMU_DDS_PROFILE=/path/to/unicast-peers.xml dmu-operator ...
     dmu-agents reads the participant profile named "dmu"; its leases and QoS stay the
     project's (docs/architecture.md). maxInitialPeersRange is how many DDS participants
     (processes) per host the announcements reach: the blackboard, the agents, the operator
     bridges and dmu-ctl of one host, on one domain. -->
<dds>
  <profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>dmu-udp</transport_id>
        <type>UDPv4</type>
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="dmu">
      <rtps>
        <userTransports>
          <transport_id>dmu-udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <initialPeersList>
            <!-- One locator per host of the session. -->
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
            <locator>
              <udpv4>
                <address>192.0.2.10</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
