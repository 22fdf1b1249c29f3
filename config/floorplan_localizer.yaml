# Default parameters of the floorplan_localizer node (ROS 2 params-file layout).
# Names are a contract (SPEC 3.3); every value here is the built-in default.
floorplan_localizer:
  ros__parameters:
    frames:
      map: map
      odom: odom
      base: base_link
    topics:
      image: camera/image_raw
      depth: camera/depth/image_raw
      camera_info: camera/camera_info
      floorplan: floorplan
      imu: imu/data
      ground_truth: ground_truth/camera_pose
    floorplan:
      path: ""              # PNG/JPG or map_server YAML; empty = use the floorplan topic
      resolution: 0.0       # metres per floorplan pixel; 0 = unknown (poses in plan pixels)
      origin: [0.0, 0.0, 0.0]  # [x, y, yaw] of the image's bottom-left corner in frames.map
    reconstruction:
      backend: depth        # depth | pi3 | vggt
      model_path: ""
    gravity:
      source: odom          # odom | imu | geocalib | upright
    matcher:
      backend: classical    # classical | learned
      model_path: ""
    alignment:
      known_scale: false
    chunk:
      max_views: 10
    random_seed: 0
