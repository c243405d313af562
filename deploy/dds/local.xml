<?xml version="1.0" encoding="UTF-8" ?>
<!-- dmu-agents on one host, at full speed: shared memory between the processes, UDP beside it
     (Fast DDS's builtin transports; the same as `--transport builtin`). Faster than the
     default UDP for large scenes, but after a SIGKILL Fast DDS 2.9.1 may keep writing to the
     dead process's segment (docs/architecture.md): for sessions without faults, and clean the
     leftovers with `fastdds shm clean` (dmu-launch does).
       DMU_DDS_PROFILE=deploy/dds/local.xml deploy/run-scenario.sh ... -->
<dds>
  <profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>dmu-shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>dmu-udp</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="dmu">
      <rtps>
        <userTransports>
          <transport_id>dmu-shm</transport_id>
          <transport_id>dmu-udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
