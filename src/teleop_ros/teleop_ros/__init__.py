"""ROS 2 glue shared by every node of the testbed (conversions, QoS, parameters, lock-step)."""
