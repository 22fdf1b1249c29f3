# A ground robot with an RGB-D camera and wheel odometry, replayed from a bag: metric depth
# reconstruction, gravity from the odom frame, a floorplan with a known resolution so the
# Sim(2) scale is fixed. Only the values that differ from the defaults are given.
/**:
  ros__parameters:
    use_sim_time: true
floorplan_localizer:
  ros__parameters:
    floorplan:
      path: maps/office.yaml     # map_server YAML (image, resolution, origin)
      resolution: 0.05
      origin: [-12.5, -8.0, 0.0]
    reconstruction:
      backend: depth
    gravity:
      source: odom
    alignment:
      known_scale: true
      min_inliers: 15
    chunk.max_views: 12          # dotted names work too
    chunk.min_translation_m: 0.3
    chunk.min_rotation_deg: 15.0
    chunk.max_time_span_s: 20.0
    tf:
      buffer_duration_s: 15.0
      tolerance_s: 0.1
    random_seed: 7
