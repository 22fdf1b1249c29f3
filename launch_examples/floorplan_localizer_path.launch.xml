<!-- Launch floorplan_localizer on a robot with an RGB-D camera without colcon (ROS 2 XML
     launch file); the same as floorplan_localizer_path.launch.py. The binary built by cargo
     is started by its path with the usual ROS arguments. After colcon build, use the
     package's floorplan_localizer.launch.xml instead. From the repository root:
       ros2 launch ./launch_examples/floorplan_localizer_path.launch.xml \
           executable:=$PWD/target/release/floorplan_localizer namespace:=robot1
     tests/launch_examples.rs parses the command below with the node's own ROS-arguments parser. -->
<launch>
  <arg name="params_file" default="launch_examples/robot_rgbd.yaml" description="ROS 2 params file"/>
  <arg name="namespace" default="" description="robot namespace, no leading /"/>
  <arg name="executable" default="target/release/floorplan_localizer" description="path of the floorplan_localizer binary"/>
  <arg name="use_sim_time" default="false" description="take time from /clock"/>
  <arg name="log_level" default="info" description="log level"/>
  <executable output="screen"
      cmd="$(var executable) --ros-args --params-file $(var params_file) -p use_sim_time:=$(var use_sim_time) -r __ns:=/$(var namespace) -r camera/depth/image_raw:=/camera/aligned_depth_to_color/image_raw -r camera/camera_info:=/camera/aligned_depth_to_color/camera_info -r camera/image_raw:=/camera/color/image_raw --log-level $(var log_level)"/>
</launch>
