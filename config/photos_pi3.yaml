# A collection of handheld photos (the paper's in-the-wild setting): pi3 reconstruction,
# GeoCalib gravity, the learned DINOv3 matcher. Photos carry no odometry, so every photo is
# kept (no motion or time triggers) and the scale is estimated. Model files are not bundled
# (method.md §2): point these paths at your exports.
floorplan_localizer:
  ros__parameters:
    floorplan:
      path: plans/building.png
    reconstruction:
      backend: pi3
      model_path: models/pi3.onnx
    gravity:
      source: geocalib
      model_path: models/geocalib.onnx
    matcher:
      backend: learned
      model_path: models/dinov3_vitb16_lora.onnx
    chunk:
      max_views: 10              # the paper's speed sweet spot
      min_translation_m: 0.0
      min_rotation_deg: 0.0
      max_time_span_s: 0.0
    random_seed: 42
