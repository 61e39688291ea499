<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>eh_msgs_util</name>
  <version>0.1.0</version>
  <description>Servo bench message contract: maps bench signals to and from standard ROS 2 messages, topic names, QoS, time helpers, parameter files, and the bench recorder.</description>
  <maintainer email="maintainers@eh-bench.invalid">eh-bench maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- Compiled plant and law kernels (jit.py) where numba is installed; a pure-Python fallback otherwise. -->
  <exec_depend>python3-numba</exec_depend>
  <!-- The recorder writes its bags with the MCAP library and takes the message
       definitions from rosbags' type store (PyPI: mcap, rosbags). rosdep has no
       key for either (rosdistro's rosdep/python.yaml); these are keys in the form
       rosdep uses for packages installed with pip (python3-<name>-pip), to be
       added there or in a local rosdep source before `rosdep install`. -->
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- The live view (live_node) serves the bench with the Foxglove SDK (PyPI: foxglove-sdk);
       the same pip-style key. -->
  <exec_depend>python3-foxglove-sdk-pip</exec_depend>
  <!-- launch/recorder.launch.py, launch/live.launch.py -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
