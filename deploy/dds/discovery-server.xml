<?xml version="1.0" encoding="UTF-8" ?>
<!-- dmu-agents with a Fast DDS discovery server: every process of the session is a client of
     one server, and discovery traffic goes through it instead of multicast — for networks
     without multicast and for sessions of many processes (no N x N announcements).
     Start the server on a host every other host can reach (server id 0, its default prefix):
       fastdds discovery -i 0 -l 10.0.0.1 -p 11811
     then copy this file, put the server's address in it, and give it to every process:
       DMU_DDS_PROFILE=/path/to/discovery-server.xml deploy/run-scenario.sh ...
     dmu-agents reads the participant profile named "dmu"; its leases and QoS stay the
     project's (docs/architecture.md). The server keeps nothing: if it dies, running processes
     keep their matches, new ones wait until it is back. -->
<dds>
  <profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
    <participant profile_name="dmu">
      <rtps>
        <builtin>
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
              <!-- The prefix of `fastdds discovery -i 0`. -->
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  <locator>
                    <udpv4>
                      <address>127.0.0.1</address>
                      <port>11811</port>
                    </udpv4>
                  </locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
