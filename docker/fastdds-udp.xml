<?xml version="1.0" encoding="UTF-8"?>
<!-- UDP-only Fast DDS profile: for containers that do not share /dev/shm with their peers.
     Set FASTRTPS_DEFAULT_PROFILES_FILE to this file. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>inhabit_udp</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>1048576</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="inhabit_udp_participant" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>inhabit_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
