"""Launch floorplan_localizer on a robot with an RGB-D camera, without colcon (ROS 2 Python
launch file): the binary built by `cargo build --release` is started by its path with
ExecuteProcess and the usual --ros-args. After `colcon build`, use the package's
floorplan_localizer.launch.py instead (`ros2 launch floorplan_localizer ...`). Usage, from the
repository root (paths are relative to the working directory):

    ros2 launch ./launch_examples/floorplan_localizer_path.launch.py \
        executable:=$PWD/target/release/floorplan_localizer \
        params_file:=launch_examples/robot_rgbd.yaml namespace:=robot1

The remaps below fit a RealSense driver (`aligned_depth_to_color`); change them to your
camera's topics. The same launch in XML: floorplan_localizer_path.launch.xml.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess
from launch.substitutions import LaunchConfiguration


def generate_launch_description():
    params_file = LaunchConfiguration("params_file")
    namespace = LaunchConfiguration("namespace")
    executable = LaunchConfiguration("executable")
    use_sim_time = LaunchConfiguration("use_sim_time")
    log_level = LaunchConfiguration("log_level")
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "params_file",
                default_value="launch_examples/robot_rgbd.yaml",
                description="ROS 2 params file (floorplan_localizer: ros__parameters:)",
            ),
            DeclareLaunchArgument(
                "namespace", default_value="", description="robot namespace, no leading /"
            ),
            DeclareLaunchArgument(
                "executable",
                default_value="target/release/floorplan_localizer",
                description="path of the floorplan_localizer binary",
            ),
            DeclareLaunchArgument(
                "use_sim_time", default_value="false", description="take time from /clock"
            ),
            DeclareLaunchArgument("log_level", default_value="info", description="log level"),
            ExecuteProcess(
                cmd=[
                    executable,
                    "--ros-args",
                    "--params-file",
                    params_file,
                    "-p",
                    ["use_sim_time:=", use_sim_time],
                    "-r",
                    ["__ns:=/", namespace],
                    "-r",
                    "camera/depth/image_raw:=/camera/aligned_depth_to_color/image_raw",
                    "-r",
                    "camera/camera_info:=/camera/aligned_depth_to_color/camera_info",
                    "-r",
                    "camera/image_raw:=/camera/color/image_raw",
                    "--log-level",
                    log_level,
                ],
                output="screen",
            ),
        ]
    )
