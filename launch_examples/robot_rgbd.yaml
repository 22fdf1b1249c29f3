# Live robot with an RGB-D camera (e.g. a RealSense D435 with aligned depth) and wheel
# odometry publishing odom -> base_link on /tf. Metric depth reconstruction, gravity from the
# odom frame (REP-105), a map_server floorplan with a known resolution so the Sim(2) scale is
# fixed. Used by floorplan_localizer.launch.py / .launch.xml; loaded by tests/launch_examples.rs.
# Only the values that differ from config/floorplan_localizer.yaml are given.
/**:
  ros__parameters:
    use_sim_time: false
/**/floorplan_localizer:  # this node in any namespace (namespace:=robot1 too)
  ros__parameters:
    frames:
      map: map
      odom: odom
      base: base_link
    topics:                            # the launch files remap these to the driver's topics
      depth: camera/depth/image_raw
      camera_info: camera/camera_info
    floorplan:
      path: maps/office.yaml           # map_server YAML (image, resolution, origin)
      resolution: 0.05
      origin: [-12.5, -8.0, 0.0]
    reconstruction:
      backend: depth
      depth_stride_px: 4               # VGA depth: every 4th pixel is plenty for a 512 px map
      min_depth_m: 0.3                 # the D435's minimum range
      max_depth_m: 6.0                 # farther depth is too noisy on stereo cameras
    gravity:
      source: odom
    alignment:
      known_scale: true
      min_inliers: 15
    chunk:
      max_views: 10
      min_translation_m: 0.3
      min_rotation_deg: 15.0
      max_time_span_s: 20.0
    tf:
      buffer_duration_s: 15.0
      tolerance_s: 0.05
      message_wait_s: 0.5
    random_seed: 0
