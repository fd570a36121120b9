<?xml version="1.0" encoding="UTF-8"?>
<!--
  The Fast DDS participant profile every mm_control entry point uses unless the user set
  FASTRTPS_DEFAULT_PROFILES_FILE (mm_common/ros_env.py; docs/architecture.md "Discovery").

  Two settings change. The participant announcement period: 0.25 s instead of Fast DDS's 3 s. A
  participant learns of a newer one from that one's announcements, but the newer one learns of
  the older only at the older one's next periodic announcement; on localhost the initial peers
  reach only participant ids 0-3, so in a graph of five or more processes start-up waited up to
  3 s for that (measured: the runner saw every node after 3.6 s with the default, 1.2 s with
  this). Discovery stays on this host: ROS_AUTOMATIC_DISCOVERY_RANGE is applied by
  rmw_fastrtps on top of this profile (multicast listening cleared, 127.0.0.1 the only peer).
  And a reliable writer's heartbeat period: 0.1 s instead of 3 s. A reader that lost a sample
  on the way (a starved recorder's full transport queue) asks for it again only after a
  heartbeat, and until then holds back every later sample of that writer: with 3 s, a short
  run's recording of the stream ended there (seen: /clock stopped 0.35 s before a 2 s reset
  and never resumed, nothing counted as lost).
  Transports, lease duration and QoS are Fast DDS's and rmw_fastrtps's defaults.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="mm_control_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>250000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
    <data_writer profile_name="mm_control_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
