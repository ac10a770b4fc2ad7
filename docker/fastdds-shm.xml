<?xml version="1.0" encoding="UTF-8"?>
<!-- Same-host profile: shared memory for data, UDP for discovery and for peers on other hosts.
     Set FASTRTPS_DEFAULT_PROFILES_FILE to this file. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>inhabit_shm</transport_id>
        <type>SHM</type>
        <segment_size>16777216</segment_size>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>inhabit_udp</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="inhabit_shm_participant" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>inhabit_shm</transport_id>
          <transport_id>inhabit_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
