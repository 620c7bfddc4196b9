"""teleop_core: the ROS-free numerics of the bilateral teleoperation testbed.

Arm dynamics, the RBF network, control laws, delay profiles and the delay line, force models,
scenarios, the monolithic simulation, metrics and figures. Nothing here imports rclpy.
"""

__version__ = '0.1.0'
