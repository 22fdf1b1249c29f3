<!-- Replay a recorded bag into the live node with simulated time: `ros2 bag play` with its clock option
     publishes /clock (rosgraph_msgs/Clock) from the bag's timestamps, and the node runs with
     use_sim_time (config/bag_replay_sim_time.yaml of the package), so its TF lookups, chunk
     spans and output stamps follow the bag. After colcon build and sourcing install/setup.bash:
       ros2 launch floorplan_localizer floorplan_localizer_bag.launch.xml bag:=/path/to/bag
     Record the outputs with `ros2 bag record /floorplan_pose /floorplan_localizer/alignment /tf`.
     Offline, without DDS, the `floorplan_localizer replay` command does the same. -->
<launch>
  <arg name="bag" description="rosbag2 directory to play"/>
  <arg name="rate" default="1.0" description="playback rate"/>
  <arg name="params_file" default="$(find-pkg-share floorplan_localizer)/config/bag_replay_sim_time.yaml" description="ROS 2 params file"/>
  <node pkg="floorplan_localizer" exec="floorplan_localizer" name="floorplan_localizer" output="screen">
    <param from="$(var params_file)"/>
    <param name="use_sim_time" value="true"/>
  </node>
  <executable output="screen" cmd="ros2 bag play --clock 100 --rate $(var rate) --delay 2.0 $(var bag)"/>
</launch>
