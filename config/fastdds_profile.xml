<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Discovery settings for Fast DDS (rmw_fastrtps_cpp, the ROS 2 Jazzy default) that every ROS
  process this package starts gets through FASTRTPS_DEFAULT_PROFILES_FILE (set by
  arc-force-control run / reproduce and by the test fixtures, unless it is set already;
  ARC_DDS_PROFILE=off leaves Fast DDS at its own defaults).

  Why: a participant announces itself 5 times 100 ms apart when it starts, then every 3 s.
  A node that starts, or creates its first endpoint, after another's initial announcements
  were missed waits for that 3 s announcement: the 3 s start-up waits measured here in about
  half of the runs. Announcing 20 times 100 ms apart, then every 0.5 s, gets two processes
  started a second apart matched within about 0.1 s. Only the announcements' timing changes
  (the lease duration, 20 s, does not); on the loopback interface their traffic is small.
-->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <participant profile_name="arc_force_control_discovery" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <initialAnnouncements>
              <count>20</count>
              <period><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
            <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
