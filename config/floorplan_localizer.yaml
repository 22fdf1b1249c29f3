# Default parameters of the floorplan_localizer node (ROS 2 params-file layout).
# Names are a contract (method.md §3.3); every value here is the built-in default
# (tests/config_files.rs checks that this file equals `Params::default()`).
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
      initial_pose: /initialpose
    floorplan:
      path: ""              # PNG/JPG, map_server YAML or DXF; empty = use the floorplan topic
      wall_layers: ""       # DXF / SVG: layers (SVG: group ids) holding walls, comma separated; empty = every layer
      wall_colours: ""      # raster: colours of the wall layers ("#00ff00, ..."; `walls` lists them) or "auto"; empty = all ink
      resolution: 0.0       # metres per floorplan pixel; 0 = unknown (poses in plan pixels)
      origin: [0.0, 0.0, 0.0]  # [x, y, yaw] of the image's bottom-left corner in frames.map
    reconstruction:
      backend: depth        # depth | pi3 | vggt
      model_path: ""
      depth_stride_px: 0    # depth backend: every n-th pixel in both directions; 0 = 2, or width / 160 above 320 px
      min_depth_m: 0.1
      max_depth_m: 20.0
      point_stride_px: 1    # pi3 / vggt: every n-th pixel's point
    gravity:
      source: odom          # odom | imu | geocalib | upright
      model_path: ""        # GeoCalib network (gravity.source: geocalib)
    matcher:
      backend: classical    # classical | learned | ground_truth (test instrument)
      model_path: ""
      min_confidence: 0.6   # reject a chunk whose matcher confidence is below this (see README: score curve)
      threads: 2            # worker threads of the classical search (1 or 2); poses do not depend on it
    onnx:                   # ONNX Runtime for the learned backends (docs/models.md)
      runtime_path: ""      # empty = ORT_DYLIB_PATH, then .onnxruntime/ (scripts/setup_onnxruntime.sh)
      device: cpu           # cpu | cuda
      threads: 2            # intra-op threads per model (0 = ONNX Runtime's choice)
      max_memory_mb: 1024   # most MiB one model tensor may take (checked before allocating)
    alignment:
      known_scale: false
      min_score: 0.0        # reject a chunk whose inlier fraction is below this
      min_inliers: 10       # reject a chunk with fewer RANSAC inliers
    tracker:                # localization over time (robot mode): a belief over map <- odom
      enabled: true         # false = each chunk on its own (photo collections, no odometry)
      drift_m_per_m: 0.05   # odometry drift: sd per metre travelled
      drift_rad_per_rad: 0.05  # sd per radian turned
      drift_rad_per_m: 0.01    # yaw sd per metre travelled
      cell_m: 0.2              # belief cells on the drawing (m) ...
      yaw_bins: 72             # ... and yaw bins over the circle
      kidnap_per_m: 0.01       # chance per metre of being carried elsewhere
      null_per_m: 0.005        # chance per metre that the drawing stops explaining the views
      null_prior: 0.2          # mass of "no place on this drawing" at the start
      evidence_weight: 1.0     # weight of a chunk's calibrated evidence
      localized_probability: 0.95  # publish only when the leading place holds this much ...
      min_support: 2           # ... its walls were confirmed by this many chunks ...
      min_travel_m: 1.0        # ... after this much travel
      switch_chunks: 2         # chunks a new place must lead before poses switch to it
      mode_radius_m: 1.0       # a place: the mass within this distance ...
      mode_radius_deg: 15.0    # ... and this yaw
      window_m: 5.0            # while LOCALIZED, chunks are scored this near the fix ...
      window_deg: 20.0         # ... and this near its yaw
      submap_chunks: 3         # chunks merged in odom to refine the fix (0 = the chunk alone)
      max_hypotheses: 20       # places reported on ~/hypotheses
      set_initial_pose: false  # start from initial_pose instead of global localization
      initial_pose: [0.0, 0.0, 0.0]  # [x, y, yaw] of frames.base in frames.map
      initial_pose_sigma_m: 0.5
      initial_pose_sigma_rad: 0.26
    chunk:
      max_views: 10         # 1..=150 (method.md §1.1)
      min_translation_m: 0.25  # skip a view that moved less than this ...
      min_rotation_deg: 10.0   # ... and turned less than this since the last kept view
      max_time_span_s: 30.0    # close a chunk before it spans more; 0 = no limit
    density:                # method.md §1.3 constants
      size_px: 512
      margin_fraction: 0.1
      confidence_percentile: 45.0
      height_percentile_min: 5.0
      height_percentile_max: 80.0
      horizontal_percentile: 2.5
      gamma: 0.5
    ransac:                 # method.md §1.6
      threshold_px: 20.48   # 0.04 * 512
      max_iterations: 2000
      confidence: 0.99
    tf:
      buffer_duration_s: 10.0
      tolerance_s: 0.05     # lookups this far past the stored stamps use the nearest one
      message_wait_s: 0.5   # an image waits this long (receive time) for its transform
    queue:
      depth: 10             # live node: messages kept per input stream; the oldest is dropped
    publish:
      overlay: false        # live node: ~/overlay (rgb8), density and cameras drawn on the floorplan
      belief: false         # live node: ~/belief (mono8), the belief of localization seen from above
      walls: false          # live node: ~/walls (mono8, latched), the wall mask read from the floorplan
      map: true             # live node: map (OccupancyGrid, latched) from the wall mask, when the resolution is known
      hypotheses_markers: true  # live node: ~/hypotheses_markers (MarkerArray), the belief's modes for RViz
    dds:
      only_loopback: false  # 127.0.0.1 only (also with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST)
    lifecycle:
      autostart: true       # configure + activate at start; false: wait for ~/change_state (nav2 lifecycle_manager)
    random_seed: 0
    use_sim_time: false
    transform_tolerance: 0.1   # s map -> odom is future-dated by (as nav2_amcl)
    tf_publish_rate: 10.0      # Hz republishing the latest map -> odom; 0 = per chunk only
    tf_mode: map_odom          # map_odom | none | map_base (robots without odometry)
    diagnostics_rate: 1.0      # Hz
