<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS defaults for the testbed's nodes (teleop_ros.runner.dds_defaults applies this file
     unless FASTRTPS_DEFAULT_PROFILES_FILE or FASTDDS_DEFAULT_PROFILES_FILE names another).
     A reliable writer learns that a reader has its last samples from the reader's
     acknowledgement, which answers the writer's heartbeat; Fast DDS's default heartbeat period
     is 3 s, so a node that waits for its last samples to be acknowledged before it exits
     (plant_sim at the end of a run, the bag player) waited up to 3 s. 50 ms instead: about
     20 small messages a second per writer and reader pair. Every QoS policy still comes from
     the node (RMW_FASTRTPS_USE_QOS_FROM_XML is not set). -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <publisher profile_name="teleop_publisher" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
    </times>
  </publisher>
</profiles>
