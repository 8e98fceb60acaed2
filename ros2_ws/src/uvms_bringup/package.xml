<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>uvms_bringup</name>
  <version>0.1.0</version>
  <description>Composes the UVMS suite: the main job (run_suite), the table of its nodes, the container hosting mission, guidance and sim in one process, the launch file and the ROS-free closed loop.</description>
  <maintainer email="uvms@example.org">UVMS motion planning maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>uvms_msgs</exec_depend>
  <exec_depend>uvms_core</exec_depend>
  <exec_depend>uvms_ros</exec_depend>
  <exec_depend>uvms_guidance</exec_depend>
  <exec_depend>uvms_mission</exec_depend>
  <exec_depend>uvms_sim</exec_depend>
  <exec_depend>uvms_bridge</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
