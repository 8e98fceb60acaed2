<?xml version="1.0" encoding="UTF-8"?>
<!-- Fast DDS profile of the suite's nodes (rmw_fastrtps, the default RMW of ROS 2 Jazzy).
     Loaded through FASTRTPS_DEFAULT_PROFILES_FILE, which each node sets to this file unless the
     environment already names a profile file (then put the same writer times in yours).

     heartbeatPeriod: how often a reliable writer asks its readers what they miss (Fast DDS: 3 s).
     A reader that lost a sample (a full shared-memory buffer on a loaded machine) gets it again
     within one period, and a stopping node's wait for its readers' acknowledgements ends after
     about one period. ROS QoS (history, reliability, durability) still comes from the code. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="uvms_suite_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>50000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
