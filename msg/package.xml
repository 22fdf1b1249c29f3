<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypenamespace="http://www.w3.org/2001/XMLSchema"?>
<!-- The ROS 2 interface package of floorplan_localizer: builds msg/ChunkAlignment.msg with
     rosidl so that standard tools (ros2 topic echo, ros2 bag, rqt) can decode ~/alignment.
     Build it with colcon from the repository root, with msg/ as the base path (SPEC 3.2).
     tests/ros_package.rs checks that this file, CMakeLists.txt and the .msg files agree. -->
<package format="3">
  <name>floorplan_localizer</name>
  <version>0.1.0</version>
  <description>Messages of the floorplan_localizer node (SceneAligner floorplan localization): ChunkAlignment.</description>
  <maintainer email="maintainers@floorplan-localizer.invalid">floorplan_localizer maintainers</maintainer>
  <license>MIT OR Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
