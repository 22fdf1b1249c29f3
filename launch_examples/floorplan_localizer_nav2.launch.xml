<!-- floorplan_localizer in the localization slot of a nav2 bringup, in place of amcl: the node
     starts unconfigured (lifecycle.autostart false) and nav2's lifecycle manager configures
     and activates it, as it does amcl and map_server. The node serves the drawing on `map`
     itself, so no map_server is needed. It does not speak bond (nav2's heartbeat), so the
     manager's bond_timeout is 0 (off). After colcon build and sourcing install/setup.bash:
       ros2 launch floorplan_localizer floorplan_localizer_nav2.launch.xml namespace:=robot1
     Then start nav2's navigation servers (navigation_launch.py) as usual. -->
<launch>
  <arg name="params_file" default="$(find-pkg-share floorplan_localizer)/config/robot_rgbd.yaml" description="ROS 2 params file"/>
  <arg name="namespace" default="" description="robot namespace, no leading /"/>
  <arg name="use_sim_time" default="false" description="take time from /clock"/>
  <node pkg="floorplan_localizer" exec="floorplan_localizer" name="floorplan_localizer" namespace="$(var namespace)" output="screen">
    <param from="$(var params_file)"/>
    <param name="use_sim_time" value="$(var use_sim_time)"/>
    <param name="lifecycle.autostart" value="false"/>
    <remap from="camera/depth/image_raw" to="/camera/aligned_depth_to_color/image_raw"/>
    <remap from="camera/camera_info" to="/camera/aligned_depth_to_color/camera_info"/>
  </node>
  <node pkg="nav2_lifecycle_manager" exec="lifecycle_manager" name="lifecycle_manager_localization" namespace="$(var namespace)" output="screen">
    <param name="use_sim_time" value="$(var use_sim_time)"/>
    <param name="autostart" value="true"/>
    <param name="node_names" value="[floorplan_localizer]"/>
    <param name="bond_timeout" value="0.0"/>
  </node>
</launch>
