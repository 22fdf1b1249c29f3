<!-- Launch floorplan_localizer on a robot with an RGB-D camera (ROS 2 XML launch file); the
     same as floorplan_localizer.launch.py. After colcon build and sourcing install/setup.bash:
       ros2 launch floorplan_localizer floorplan_localizer.launch.xml namespace:=robot1
     Without colcon: floorplan_localizer_path.launch.xml. tests/launch_examples.rs turns the
     node below into the command line launch_ros gives it and parses that with the node's own
     ROS-arguments parser. -->
<launch>
  <arg name="params_file" default="$(find-pkg-share floorplan_localizer)/config/robot_rgbd.yaml" description="ROS 2 params file"/>
  <arg name="namespace" default="" description="robot namespace, no leading /"/>
  <arg name="use_sim_time" default="false" description="take time from /clock"/>
  <arg name="log_level" default="info" description="log level"/>
  <node pkg="floorplan_localizer" exec="floorplan_localizer" name="floorplan_localizer" namespace="$(var namespace)" output="screen" ros_args="--log-level $(var log_level)">
    <param from="$(var params_file)"/>
    <param name="use_sim_time" value="$(var use_sim_time)"/>
    <remap from="camera/depth/image_raw" to="/camera/aligned_depth_to_color/image_raw"/>
    <remap from="camera/camera_info" to="/camera/aligned_depth_to_color/camera_info"/>
    <remap from="camera/image_raw" to="/camera/color/image_raw"/>
  </node>
</launch>
