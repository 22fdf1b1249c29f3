# Replaying a recorded bag with `ros2 bag play --clock BAG` while the node runs live: every
# node takes its time from /clock (rosgraph_msgs/Clock) because use_sim_time is true, so TF
# lookups, chunk time spans and output stamps follow the bag, not the wall clock.
# (`floorplan_localizer replay BAG --params FILE` does the same offline, faster than real time,
# without DDS.) Used by floorplan_localizer_bag.launch.xml; loaded by tests/launch_examples.rs.
/**:
  ros__parameters:
    use_sim_time: true
/**/floorplan_localizer:  # this node in any namespace (namespace:=robot1 too)
  ros__parameters:
    floorplan:
      path: ""                         # the bag's latched /floorplan topic
      resolution: 0.05
      origin: [-0.5, -0.5, 0.0]
    reconstruction:
      backend: depth
    gravity:
      source: odom
    alignment:
      known_scale: true
    chunk:
      max_views: 5
      min_translation_m: 0.0           # keep every recorded view
      min_rotation_deg: 0.0
    tf:
      buffer_duration_s: 30.0          # bags may burst after a pause: keep more history
      message_wait_s: 1.0
    random_seed: 3
