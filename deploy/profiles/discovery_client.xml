<?xml version="1.0" encoding="UTF-8" ?>
<!-- A participant that discovers its peers through a discovery server instead of multicast (clusters and
     clouds often drop multicast). Start the server with deploy/launch/discovery_server.sh on one host and put
     its address below (the prefix is that of server id 0). Without editing this file, the environment variable
     ROS_DISCOVERY_SERVER=IP:11811 does the same for every participant of a process. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="hjarl_discovery_client" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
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
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
