# Row-major 6x6 covariance over (x, y, z, rotation about x, y, z).
geometry_msgs/Pose pose
float64[36] covariance
