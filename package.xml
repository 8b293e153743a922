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

  <!-- Every module the package imports (test/test_package_xml.py checks that). -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <!-- The launch files in launch/, and `ros2 launch` to start them. -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ros2launch</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!--
    The bag tools use the PyPI packages rosbags and mcap; Ubuntu packages neither, so
    their rosdep keys install them with pip (rosdistro rosdep/python.yaml):
    python3-rosbags-pip is rosbags (it brings backports.zstd, the zstd of the bag
    writer before Python 3.14), and mcap comes as the dependency of mcap-ros2-support
    (the mcap package's ROS 2 decoder, which requires mcap itself). On Ubuntu 24.04
    pip needs PIP_BREAK_SYSTEM_PACKAGES=1 for rosdep's pip keys, or a virtual
    environment: README, "With ROS 2 Jazzy installed (colcon)".
  -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>mcap-ros2-support</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>launch_testing</test_depend>
  <test_depend>launch_testing_ros</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
