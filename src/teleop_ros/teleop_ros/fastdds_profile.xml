<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS defaults for the testbed's nodes (teleop_ros.runner.dds_defaults applies this file
     unless FASTRTPS_DEFAULT_PROFILES_FILE or FASTDDS_DEFAULT_PROFILES_FILE names another).
     A reliable writer learns that a reader has its last samples from the reader's
     acknowledgement, which answers the writer's heartbeat; Fast DDS's default heartbeat period
     is 3 s, so a node that waits for its last samples to be acknowledged before it exits
     (plant_sim at the end of a run, the bag player) waited up to 3 s. 50 ms instead: about
     20 small messages a second per writer and reader pair.
     A participant announces itself (SPDP) a few times at its start, then every 3 s by
     default. Two of a graph's processes that start within a few hundred ms of each other can
     miss each other's first announcements, and then meet only at the next periodic one:
     teleop-launch waited 1.2-2.0 s for that between its last node being ready and step 0.
     Every 250 ms instead (a few hundred bytes a second per participant): 0.00-0.03 s.
     After a reliable writer sends a sample to a reader, it ignores that reader's negative
     acknowledgements for the nack suppression duration (Fast DDS's default: 0) by a timer of
     the reader's. With 0, that timer expired at once after every sample, and arming it again
     woke the participant's event thread on every publish: about one thread switch and 10-15 us
     of CPU per publish. 5 ms instead: one wake-up per reader per 5 ms at most, and a lost
     sample is repaired at most 5 ms later than it would be (repairs already wait for the next
     heartbeat and the 5 ms NACK response delay; the real-time control path reads best-effort
     and is not repaired at all).
     Every QoS policy still comes from the node (RMW_FASTRTPS_USE_QOS_FROM_XML is not set). -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="teleop_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseAnnouncement><sec>0</sec><nanosec>250000000</nanosec></leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
  <publisher profile_name="teleop_publisher" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
      <nackSupressionDuration><sec>0</sec><nanosec>5000000</nanosec></nackSupressionDuration>
    </times>
  </publisher>
</profiles>
