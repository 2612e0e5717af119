<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>rsu_planner</name>
  <version>0.1.0</version>
  <description>Road-side unit planner: quintic lane-change trajectories, the paper's costs and constraints, NSGA-II Pareto front, and the planner node.</description>
  <maintainer email="dev@paretolane.example.com">ParetoLane developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>lc_msgs</exec_depend>
  <exec_depend>lc_ros</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>vehicle_sim</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-pymoo-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
