"""Record, replay and analyse runs as rosbag2 bags with MCAP storage.

The writer, reader, recovery, info and analysis need no ROS (only the ``mcap`` packages and the
message definitions on disk); the recorder and the player are rclpy nodes.
"""
