<?xml version="1.0" encoding="UTF-8" ?>
<!-- For MB samples (policy weights of large networks, experience batches, snapshot chunks) across hosts:
     8 MiB UDP socket buffers and a 16 MiB shared-memory segment, so a burst of large fragments is not dropped
     by the kernel and re-sent. The OS must allow the buffers: sysctl -w net.core.rmem_max=8388608
     net.core.wmem_max=8388608 (Fast DDS silently falls back to the OS limit otherwise). -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>hjarl_udp_large</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>8388608</sendBufferSize>
        <receiveBufferSize>8388608</receiveBufferSize>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>hjarl_shm_large</transport_id>
        <type>SHM</type>
        <segment_size>16777216</segment_size>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="hjarl_large_data" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>hjarl_shm_large</transport_id>
          <transport_id>hjarl_udp_large</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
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
