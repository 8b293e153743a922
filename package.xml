<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>antisway_ros</name>
  <version>0.1.0</version>
  <description>
    Time-optimal anti-sway control of a gantry crane: the trolley velocity, bounded by
    +/-Vmax, is switched on phase-plane switch lines (start, cruise and braking modes),
    rescaled with the cable length. ROS 2 nodes, a simulated gantry, bag recording and
    replay, and command-line tools for simulation, analysis and benchmarks.
  </description>
  <maintainer email="antisway_ros@example.com">The antisway_ros authors</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!--
    The bag tools also need the PyPI packages `mcap` and `rosbags`. rosdep has no key for
    either (rosdistro rosdep/python.yaml), so they are listed in requirements.txt and
    installed with pip: `pip install mcap rosbags`.
  -->

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
