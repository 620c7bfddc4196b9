<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>delay_channel</name>
  <version>0.1.0</version>
  <description>Delay-injecting relay of the teleoperation testbed: applies d_m(t) master to slave and d_s(t) slave to master.</description>
  <maintainer email="maintainers@teleop-testbed.org">teleop testbed maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>teleop_core</exec_depend>
  <exec_depend>teleop_ros</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
