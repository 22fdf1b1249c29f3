# The ROS 2 interface package of floorplan_localizer (SPEC 3.2): generates the C, C++ and
# Python types of ChunkAlignment so that `ros2 topic echo /floorplan_localizer/alignment` works.
# The node itself is the Rust binary and is not built here.
#   colcon build --base-paths msg && source install/setup.bash
cmake_minimum_required(VERSION 3.8)
project(floorplan_localizer)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "ChunkAlignment.msg"
  DEPENDENCIES std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
