"""launch_examples/floorplan_localizer.launch.py evaluated with stand-ins for the `launch`
package (no wheel of ros2 launch exists): its launch arguments and the node command it builds
from their defaults equal those of floorplan_localizer.launch.xml, whose command
tests/launch_examples.rs parses with the node's own --ros-args parser. (No DDS here.)"""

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


class DeclareLaunchArgument:
    def __init__(self, name, default_value=None, description=""):
        self.name, self.default_value, self.description = name, default_value, description


class ExecuteProcess:
    def __init__(self, cmd, output=None, **kwargs):
        self.cmd, self.output, self.kwargs = cmd, output, kwargs


class LaunchDescription:
    def __init__(self, entities):
        self.entities = entities


def load_python_launch(monkeypatch):
    launch = types.ModuleType("launch")
    launch.LaunchDescription = LaunchDescription
    actions = types.ModuleType("launch.actions")
    actions.DeclareLaunchArgument = DeclareLaunchArgument
    actions.ExecuteProcess = ExecuteProcess
    subs = types.ModuleType("launch.substitutions")
    subs.LaunchConfiguration = LaunchConfiguration
    for name, module in [("launch", launch), ("launch.actions", actions),
                         ("launch.substitutions", subs)]:
        monkeypatch.setitem(sys.modules, name, module)
    path = EXAMPLES / "floorplan_localizer.launch.py"
    spec = importlib.util.spec_from_file_location("fpl_launch", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.generate_launch_description()


def resolve(part, values: dict[str, str]) -> str:
    if isinstance(part, LaunchConfiguration):
        return values[part.name]
    if isinstance(part, list):
        return "".join(resolve(p, values) for p in part)
    return part


def xml_launch():
    root = ET.parse(EXAMPLES / "floorplan_localizer.launch.xml").getroot()
    defaults = {a.get("name"): a.get("default") for a in root.iter("arg")}
    cmd = root.find("executable").get("cmd")
    for name, value in defaults.items():
        cmd = cmd.replace(f"$(var {name})", value)
    return defaults, shlex.split(cmd)


def test_python_launch_equals_the_xml_launch(monkeypatch):
    description = load_python_launch(monkeypatch)
    args = [e for e in description.entities if isinstance(e, DeclareLaunchArgument)]
    procs = [e for e in description.entities if isinstance(e, ExecuteProcess)]
    assert len(procs) == 1 and procs[0].output == "screen"
    defaults = {a.name: a.default_value for a in args}
    assert all(a.description for a in args), "every launch argument has a description"
    cmd = [resolve(part, defaults) for part in procs[0].cmd]
    xml_defaults, xml_cmd = xml_launch()
    assert defaults == xml_defaults
    assert cmd == xml_cmd
    assert cmd[1] == "--ros-args"
    assert (ROOT / cmd[cmd.index("--params-file") + 1]).is_file()


def test_namespace_argument_makes_an_absolute_namespace(monkeypatch):
    description = load_python_launch(monkeypatch)
    proc = next(e for e in description.entities if isinstance(e, ExecuteProcess))
    values = {a.name: a.default_value for a in description.entities
              if isinstance(a, DeclareLaunchArgument)}
    values["namespace"] = "robot1"
    cmd = [resolve(part, values) for part in proc.cmd]
    assert "__ns:=/robot1" in cmd
