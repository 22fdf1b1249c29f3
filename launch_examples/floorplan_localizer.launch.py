"""Launch floorplan_localizer on a robot with a depth camera (ROS 2 Python launch file).

floorplan_localizer is a standalone Rust executable, not an ament package, so it is started
with ExecuteProcess and the usual --ros-args. Usage:

    ros2 launch ./launch_examples/floorplan_localizer.launch.py \
        params_file:=config/floorplan_localizer.yaml namespace:=robot1
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess
from launch.substitutions import LaunchConfiguration


def generate_launch_description():
    params_file = LaunchConfiguration("params_file")
    namespace = LaunchConfiguration("namespace")
    executable = LaunchConfiguration("executable")
    return LaunchDescription(
        [
            DeclareLaunchArgument("params_file", default_value="config/floorplan_localizer.yaml"),
            DeclareLaunchArgument("namespace", default_value=""),
            DeclareLaunchArgument("executable", default_value="floorplan_localizer"),
            ExecuteProcess(
                cmd=[
                    executable,
                    "--ros-args",
                    "--params-file",
                    params_file,
                    "-r",
                    ["__ns:=/", namespace],
                    "-r",
                    "camera/image_raw:=/camera/color/image_raw",
                    "-r",
                    "camera/depth/image_raw:=/camera/aligned_depth_to_color/image_raw",
                    "-r",
                    "camera/camera_info:=/camera/color/camera_info",
                ],
                output="screen",
            ),
        ]
    )
