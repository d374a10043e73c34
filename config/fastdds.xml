<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS participant profile for msm_ros deployments: a short discovery lease.

  A process killed without a goodbye (SIGKILL, power loss) stays in every other participant's
  graph until its lease expires: Fast DDS's default is 20 s. While it is there, the command
  authority of msm_simulator, msm_allocator and msm_controller counts two publishers on the
  topic (the dead one and its restarted successor) and commands zero torque. With this
  profile a dead process leaves the graph within about 3 s, so a restarted node takes over
  that much sooner. A process that does not run for 3 s (starved, stopped in a debugger) is
  dropped and discovered again.

  Use it in every process of the graph:
    export FASTRTPS_DEFAULT_PROFILES_FILE=<prefix>/share/msm_ros/config/fastdds.xml
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="msm_ros_short_lease" is_default_profile="true">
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
