"""Launch floorplan_localizer on a robot with an RGB-D camera (ROS 2 Python launch file).

After `colcon build` in a workspace holding this package and `source install/setup.bash`:

    ros2 launch floorplan_localizer floorplan_localizer.launch.py namespace:=robot1

The params file defaults to the package's share/floorplan_localizer/config/robot_rgbd.yaml;
give your own with `params_file:=/path/to/params.yaml`. The remaps below fit a RealSense
driver (`aligned_depth_to_color`); change them to your camera's topics. The same launch in
XML: floorplan_localizer.launch.xml. Without colcon: floorplan_localizer_path.launch.py.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    params_file = LaunchConfiguration("params_file")
    namespace = LaunchConfiguration("namespace")
    use_sim_time = LaunchConfiguration("use_sim_time")
    log_level = LaunchConfiguration("log_level")
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "params_file",
                default_value=PathJoinSubstitution(
                    [FindPackageShare("floorplan_localizer"), "config", "robot_rgbd.yaml"]
                ),
                description="ROS 2 params file (floorplan_localizer: ros__parameters:)",
            ),
            DeclareLaunchArgument(
                "namespace", default_value="", description="robot namespace, no leading /"
            ),
            DeclareLaunchArgument(
                "use_sim_time", default_value="false", description="take time from /clock"
            ),
            DeclareLaunchArgument("log_level", default_value="info", description="log level"),
            Node(
                package="floorplan_localizer",
                executable="floorplan_localizer",
                name="floorplan_localizer",
                namespace=namespace,
                output="screen",
                parameters=[params_file, {"use_sim_time": use_sim_time}],
                remappings=[
                    ("camera/depth/image_raw", "/camera/aligned_depth_to_color/image_raw"),
                    ("camera/camera_info", "/camera/aligned_depth_to_color/camera_info"),
                    ("camera/image_raw", "/camera/color/image_raw"),
                ],
                ros_arguments=["--log-level", log_level],
            ),
        ]
    )
