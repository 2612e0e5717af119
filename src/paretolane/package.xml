<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>paretolane</name>
  <version>0.1.0</version>
  <description>ParetoLane bringup and tools: DDS environment, process management, the paretolane CLI (demo, topic, replay, bench, experiments) and the MCAP recorder.</description>
  <maintainer email="dev@paretolane.example.com">ParetoLane developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>lc_msgs</exec_depend>
  <exec_depend>lc_ros</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>vehicle_sim</exec_depend>
  <exec_depend>rsu_planner</exec_depend>
  <exec_depend>mpc_tracker</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-mcap-ros2-support-pip</exec_depend>
  <exec_depend>python3-ray-pip</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <!-- the peers (experiment peers, CommonRoad export); pinned in requirements-peers.txt -->
  <exec_depend>python3-commonroad-io-pip</exec_depend>
  <exec_depend>python3-commonroad-reactive-planner-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
