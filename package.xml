<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>model_aided_nav</name>
  <version>0.1.0</version>
  <description>
    Model-aided inertial navigation for AUVs: an error-state Kalman filter INS aided by DVL,
    position fixes, a kinetic vehicle model and a learned surge-velocity estimator, with sea
    current and model-error estimation.
  </description>
  <maintainer email="dev@model-aided-nav.local">model_aided_nav developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- rosbags is on PyPI only (no rosdep key in every distro): pip install rosbags -->
  <exec_depend>rosbags</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
