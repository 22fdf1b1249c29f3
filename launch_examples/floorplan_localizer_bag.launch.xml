<!-- Replay a recorded bag into the live node with simulated time: `ros2 bag play` with its clock option
     publishes /clock (rosgraph_msgs/Clock) from the bag's timestamps, and the node runs with
     use_sim_time (launch_examples/bag_replay_sim_time.yaml), so its TF lookups, chunk spans
     and output stamps follow the bag. From the repository root:
       ros2 launch ./launch_examples/floorplan_localizer_bag.launch.xml bag:=/path/to/bag \
           executable:=$PWD/target/release/floorplan_localizer
     Record the outputs with `ros2 bag record /floorplan_pose /floorplan_localizer/alignment /tf`.
     Offline, without DDS, the `floorplan_localizer replay` command does the same. -->
<launch>
  <arg name="bag" description="rosbag2 directory to play"/>
  <arg name="rate" default="1.0" description="playback rate"/>
  <arg name="params_file" default="launch_examples/bag_replay_sim_time.yaml" description="ROS 2 params file"/>
  <arg name="executable" default="target/release/floorplan_localizer" description="path of the floorplan_localizer binary"/>
  <executable output="screen"
      cmd="$(var executable) --ros-args --params-file $(var params_file) -p use_sim_time:=true"/>
  <executable output="screen" cmd="ros2 bag play --clock 100 --rate $(var rate) --delay 2.0 $(var bag)"/>
</launch>
