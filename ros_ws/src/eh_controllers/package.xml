<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>eh_controllers</name>
  <version>0.1.0</version>
  <description>Servo bench control laws (adaptive sliding mode of Guan and Pan 2008, and later ones), reference trajectories, and the controller node.</description>
  <maintainer email="maintainers@eh-bench.invalid">eh-bench maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>eh_msgs_util</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <!-- the adaptive laws' kernels (eh_msgs_util.jit) work on float64 arrays -->
  <exec_depend>python3-numpy</exec_depend>
  <!-- launch/controller.launch.py -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
