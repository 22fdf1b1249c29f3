# One chunk of views aligned to the floorplan (SceneAligner). Published on ~/alignment for
# every processed chunk, including rejected ones (then status gives the reason and the pose
# fields hold the best hypothesis found, if any).
std_msgs/Header header                  # stamp = newest view of the chunk; frame_id = frames.map
uint32 chunk_id                         # counts up from 0 per node run
uint32 num_views                        # views in the chunk
string status                           # "ok" or the reason it was rejected
# Sim(2) map_from_ground over the ground frame's horizontal coordinates (x, z):
#   p_map = scale * R(yaw) * p + t, heights scaled by `scale`.
float64 scale
float64 yaw                             # radians
float64 tx                              # metres (floorplan pixels when the resolution is unknown)
float64 ty
float64 score                           # matcher confidence of the chosen hypothesis (robot mode: = probability)
uint32 num_inliers                      # RANSAC inliers of the chosen hypothesis (robot mode: 0, no RANSAC)
uint32 num_correspondences              # correspondences given to RANSAC (robot mode: 0)
string matcher                          # matcher backend ("classical" | "learned")
string gravity_source                   # "odom" | "imu" | "geocalib" | "upright"
geometry_msgs/PoseStamped[] view_poses  # per view: camera optical frame in frames.map, stamp = image stamp
# Localization over time (robot mode: odometry chains the chunks). Photo collections without
# odometry (tracker.enabled false) report "per_chunk", 0 and 0.
string state                            # NOT_LOCALIZED | AMBIGUOUS | LOCALIZED | LOST | FLOORPLAN_MISMATCH | per_chunk
float64 probability                     # the leading hypothesis' probability (or the chunk's calibrated probability)
uint32 num_hypotheses                   # hypotheses the tracker holds after this chunk
