<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>lc_ros</name>
  <version>0.1.0</version>
  <description>What every ParetoLane node shares: YAML parameter schemas and their declaration as ROS parameters, QoS profiles and topic names, the lean executor, the TrafficState CDR codec, message to numpy conversions and markers, message checks and rate-limited rejection logs.</description>
  <maintainer email="dev@paretolane.example.com">ParetoLane developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>lc_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
