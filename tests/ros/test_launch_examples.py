"""The Python launch files of launch_examples/ evaluated with stand-ins for the `launch` and
`launch_ros` packages (no wheel of ros2 launch exists), each against its XML twin, whose node
tests/launch_examples.rs parses with the node's own --ros-args parser:
- floorplan_localizer.launch.py (the installed package: launch_ros Node) equals the `<node>` of
  floorplan_localizer.launch.xml: package, executable, name, namespace, params, remaps, ROS
  arguments, with the params file from the package's share directory;
- floorplan_localizer_path.launch.py (a binary by its path: ExecuteProcess) builds the command
  of floorplan_localizer_path.launch.xml. (No DDS here.)"""

from __future__ import annotations

import importlib.util
import pathlib
import shlex
import sys
import types
import xml.etree.ElementTree as ET

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "launch_examples"


class LaunchConfiguration:
    def __init__(self, name):
        self.name = name


class FindPackageShare:
    def __init__(self, package):
        self.package = package


class PathJoinSubstitution:
    def __init__(self, parts):
        self.parts = parts


class DeclareLaunchArgument:
    def __init__(self, name, default_value=None, description=""):
        self.name, self.default_value, self.description = name, default_value, description


class ExecuteProcess:
    def __init__(self, cmd, output=None, **kwargs):
        self.cmd, self.output, self.kwargs = cmd, output, kwargs


class Node:
    def __init__(self, **kwargs):
        self.kwargs = kwargs


class LaunchDescription:
    def __init__(self, entities):
        self.entities = entities


def load_python_launch(monkeypatch, name: str):
    modules = {
        "launch": {"LaunchDescription": LaunchDescription},
        "launch.actions": {"DeclareLaunchArgument": DeclareLaunchArgument,
                           "ExecuteProcess": ExecuteProcess},
        "launch.substitutions": {"LaunchConfiguration": LaunchConfiguration,
                                 "PathJoinSubstitution": PathJoinSubstitution},
        "launch_ros": {},
        "launch_ros.actions": {"Node": Node},
        "launch_ros.substitutions": {"FindPackageShare": FindPackageShare},
    }
    for module_name, names in modules.items():
        module = types.ModuleType(module_name)
        for key, value in names.items():
            setattr(module, key, value)
        monkeypatch.setitem(sys.modules, module_name, module)
    spec = importlib.util.spec_from_file_location("fpl_launch", EXAMPLES / name)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.generate_launch_description()


def resolve(part, values: dict[str, str]) -> str:
    """A substitution as text; FindPackageShare as the XML's `$(find-pkg-share PKG)`."""
    if isinstance(part, LaunchConfiguration):
        return resolve(values[part.name], values)
    if isinstance(part, FindPackageShare):
        return f"$(find-pkg-share {part.package})"
    if isinstance(part, PathJoinSubstitution):
        return "/".join(resolve(p, values) for p in part.parts)
    if isinstance(part, list):
        return "".join(resolve(p, values) for p in part)
    return part


def arguments(description) -> dict:
    return {e.name: e for e in description.entities if isinstance(e, DeclareLaunchArgument)}


def xml_root(name: str):
    return ET.parse(EXAMPLES / name).getroot()


def xml_defaults(root) -> dict[str, str]:
    return {a.get("name"): a.get("default") for a in root.iter("arg")}


def substitute(text: str, values: dict[str, str]) -> str:
    for name, value in values.items():
        text = text.replace(f"$(var {name})", value)
    return text


def test_python_node_launch_equals_the_xml_node(monkeypatch):
    description = load_python_launch(monkeypatch, "floorplan_localizer.launch.py")
    args = arguments(description)
    nodes = [e for e in description.entities if isinstance(e, Node)]
    assert len(nodes) == 1
    assert all(a.description for a in args.values()), "every argument has a description"
    defaults = {name: a.default_value for name, a in args.items()}
    root = xml_root("floorplan_localizer.launch.xml")
    xml_values = xml_defaults(root)
    assert {k: resolve(v, defaults) for k, v in defaults.items()} == xml_values
    assert xml_values["params_file"] == (
        "$(find-pkg-share floorplan_localizer)/config/robot_rgbd.yaml")

    k = nodes[0].kwargs
    assert (k["package"], k["executable"]) == ("floorplan_localizer", "floorplan_localizer")
    xml_node = root.find("node")
    assert (xml_node.get("pkg"), xml_node.get("exec")) == (k["package"], k["executable"])
    assert xml_node.get("name") == k["name"] == "floorplan_localizer"
    assert substitute(xml_node.get("namespace"), xml_values) == resolve(k["namespace"], defaults)
    assert xml_node.get("output") == k["output"] == "screen"
    assert shlex.split(substitute(xml_node.get("ros_args"), xml_values)) == [
        resolve(a, defaults) for a in k["ros_arguments"]]
    files = [resolve(p, defaults) for p in k["parameters"] if not isinstance(p, dict)]
    inline = {name: resolve(v, defaults) for p in k["parameters"] if isinstance(p, dict)
              for name, v in p.items()}
    xml_params = list(xml_node.iter("param"))
    assert files == [substitute(p.get("from"), xml_values) for p in xml_params if p.get("from")]
    assert inline == {p.get("name"): substitute(p.get("value"), xml_values)
                      for p in xml_params if p.get("name")}
    assert inline == {"use_sim_time": "false"}
    assert k["remappings"] == [(r.get("from"), r.get("to")) for r in xml_node.iter("remap")]
    assert ("camera/depth/image_raw", "/camera/aligned_depth_to_color/image_raw") in (
        k["remappings"])
    # The params file named is installed there from launch_examples/ (CMakeLists.txt).
    assert (EXAMPLES / "robot_rgbd.yaml").is_file()


def path_xml_launch():
    root = xml_root("floorplan_localizer_path.launch.xml")
    defaults = xml_defaults(root)
    return defaults, shlex.split(substitute(root.find("executable").get("cmd"), defaults))


def test_python_path_launch_equals_the_xml_path_launch(monkeypatch):
    description = load_python_launch(monkeypatch, "floorplan_localizer_path.launch.py")
    args = arguments(description)
    procs = [e for e in description.entities if isinstance(e, ExecuteProcess)]
    assert len(procs) == 1 and procs[0].output == "screen"
    defaults = {name: a.default_value for name, a in args.items()}
    assert all(a.description for a in args.values()), "every argument has a description"
    cmd = [resolve(part, defaults) for part in procs[0].cmd]
    xml_values, xml_cmd = path_xml_launch()
    assert defaults == xml_values
    assert cmd == xml_cmd
    assert cmd[1] == "--ros-args"
    assert (ROOT / cmd[cmd.index("--params-file") + 1]).is_file()


def test_namespace_argument_makes_an_absolute_namespace(monkeypatch):
    description = load_python_launch(monkeypatch, "floorplan_localizer_path.launch.py")
    proc = next(e for e in description.entities if isinstance(e, ExecuteProcess))
    values = {name: a.default_value for name, a in arguments(description).items()}
    values["namespace"] = "robot1"
    cmd = [resolve(part, values) for part in proc.cmd]
    assert "__ns:=/robot1" in cmd
