<?xml version="1.0" encoding="UTF-8" ?>
<!-- hjarl's default participant: Fast DDS's builtin transports (shared memory between processes of a host,
     UDPv4 across hosts) and a 3 s participant lease, so a crashed peer is dropped quickly.
     Use: FASTRTPS_DEFAULT_PROFILES_FILE=deploy/profiles/default.xml, or --profiles deploy/profiles/default.xml. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="hjarl_default" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
