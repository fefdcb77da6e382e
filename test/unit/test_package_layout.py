"""The catkin package's layout: manifest, scripts, and the rules between followme's layers.

Read from the source (ast), nothing imported, over every module under followme/ (recursively):

1. ``followme/core/**`` imports no ROS (rospy, rosbag, rospkg, tf / tf2*, cv_bridge, actionlib,
   message_filters, dynamic_reconfigure, diagnostic_updater, any *_msgs / *_srvs, catkin's
   generated followme.msg / .srv / .cfg) and nothing of followme.ros, followme.sim, followme.tools;
   each core concern imports only the core concerns its package docstring allows
   (:data:`CORE_DEPENDENCIES`).
2. ``followme/sim/**`` imports no ROS and nothing of followme.ros or followme.tools.
3. The product nodes ``followme/ros/*.py`` (not followme/ros/sim/**) import nothing of
   followme.tools, followme.sim or followme.ros.sim, except that setup_check_node may import
   followme.tools.dependencies (the install check shares the dependency table with the offline
   check).
4. ``followme.tools`` is imported under followme/ only by followme/tools/** itself (and the
   setup_check_node exception); scripts/ run the tools.
5. Every directory of Python modules under followme/ is a package (``__init__.py``: find_packages
   in setup.py installs nothing else), and every package ``__init__.py`` and every module has a
   docstring.
6. No module holds more than :data:`MAX_MODULE_STATEMENTS` statements (a size guideline counted in
   statements, not lines, so that wrapping a line or writing a docstring never counts against it).
7. One import path per class: a class defined in one module is not re-exported by another
   (imported into ``__all__`` or with ``noqa: F401``), and every ``from followme.X import Name``
   of a class, in followme/, scripts/ and test/, names the module that defines it.
8. Every ``followme`` import in followme/ and scripts/ resolves in the source tree: the module
   (``X.py`` or the package ``X/__init__.py``) exists and defines each imported name (or has it
   as a submodule); catkin's generated modules resolve to msg/*.msg, srv/*.srv and cfg/*.cfg.
"""
import ast
import fnmatch
import os
import re
from dataclasses import dataclass
from typing import Dict, Iterator, List, Optional, Set, Tuple

import pytest
from catkin_pkg.package import parse_package

import followme

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MAX_MODULE_STATEMENTS = 320

ROS_MODULES = {"rospy", "rosbag", "roslib", "rospkg", "rosgraph", "rostest", "rosunit", "genpy",
               "genmsg", "tf", "cv_bridge", "image_geometry", "actionlib", "message_filters",
               "dynamic_reconfigure", "diagnostic_updater", "smach", "smach_ros",
               "catkin", "catkin_pkg"}
# catkin's, in the devel / install space
GENERATED = ("followme.msg", "followme.srv", "followme.cfg")

#: the core concerns each core concern may import (besides itself), as their package docstrings say
CORE_DEPENDENCIES = {
    "checks": set(),
    "model_file": set(),
    "time_sanity": {"checks"},
    "camera_view": {"checks"},
    "tracking": {"checks"},
    "target": {"checks", "tracking"},
    "perception": {"checks", "target", "tracking"},
    "follower": {"checks", "camera_view", "target"},
    "gestures": {"checks", "model_file"},
    "laser": {"checks", "camera_view", "model_file", "tracking"},
}
#: product nodes' allowed imports of offline tools: the install check's dependency table
TOOL_IMPORT_EXCEPTIONS = {"followme.ros.setup_check_node": {"followme.tools.dependencies"}}


@dataclass(frozen=True)
class Module:
    """One Python source file: dotted name (None outside followme/), path relative to REPO, tree."""

    name: Optional[str]
    path: str
    source: str
    tree: ast.Module

    @property
    def is_package(self) -> bool:
        return os.path.basename(self.path) == "__init__.py"


def _parse(path: str) -> Module:
    rel = os.path.relpath(path, REPO)
    with open(path) as stream:
        source = stream.read()
    name = None
    if rel.startswith("followme" + os.sep):
        parts = os.path.splitext(rel)[0].split(os.sep)
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
    return Module(name, rel, source, ast.parse(source, rel))


def _python_files(folder: str) -> Iterator[str]:
    for directory, dirs, files in os.walk(os.path.join(REPO, folder)):
        dirs[:] = sorted(d for d in dirs if d != "__pycache__" and not d.startswith("."))
        yield from (os.path.join(directory, f) for f in sorted(files) if f.endswith(".py"))


MODULES = [_parse(path) for path in _python_files("followme")]
BY_NAME = {m.name: m for m in MODULES}
SCRIPTS = sorted(os.listdir(os.path.join(REPO, "scripts")))
SCRIPT_MODULES = [_parse(os.path.join(REPO, "scripts", name)) for name in SCRIPTS]
TEST_MODULES = [_parse(path) for path in _python_files("test")]


def _absolute(module: Module, node: ast.ImportFrom) -> str:
    """The absolute module of a (possibly relative) ``from ... import``."""
    if not node.level:
        return node.module or ""
    package = module.name.split(".") if module.is_package else module.name.split(".")[:-1]
    base = package[:len(package) - node.level + 1]
    return ".".join(base + ([node.module] if node.module else []))


def imports(module: Module) -> Iterator[Tuple[int, str]]:
    """``(line, imported module)`` for every import anywhere in ``module`` (function bodies too);
    ``from X import n`` gives ``X.n`` where that is a followme module, else ``X``."""
    for node in ast.walk(module.tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            target = _absolute(module, node)
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                yield node.lineno, sub if sub in BY_NAME else target


def is_ros(imported: str) -> bool:
    top = imported.split(".")[0]
    return (top in ROS_MODULES or top.startswith("tf2") or top.endswith(("_msgs", "_srvs"))
            or any(imported == g or imported.startswith(g + ".") for g in GENERATED))


def within(imported: str, *packages: str) -> bool:
    return any(imported == p or imported.startswith(p + ".") for p in packages)


def matches(module: Module, pattern: str) -> bool:
    return fnmatch.fnmatch(module.path.replace(os.sep, "/"), pattern)


def violations(rule) -> List[str]:
    """``path:line imports X`` for every import of every followme module that ``rule`` refuses."""
    found = []
    for module in MODULES:
        for line, imported in imports(module):
            why = rule(module, imported)
            if why:
                found.append(f"{module.path}:{line} imports {imported} ({why})")
    return found


def core_rule(module: Module, imported: str) -> Optional[str]:
    if not within(module.name, "followme.core"):
        return None
    if is_ros(imported):
        return "ROS in followme.core"
    if within(imported, "followme.ros", "followme.sim", "followme.tools"):
        return "followme.core depends on no other layer"
    if module.name == "followme.core" or not within(imported, "followme.core"):
        return None
    concern = module.name.split(".")[2]
    if concern not in CORE_DEPENDENCIES:
        return (f"core concern {concern!r} has no entry in CORE_DEPENDENCIES: "
                "declare what it may import")
    other = imported.split(".")[2] if imported.count(".") >= 2 else None
    if other is not None and other != concern and other not in CORE_DEPENDENCIES[concern]:
        return (f"followme.core.{concern} may import only "
                f"{sorted(CORE_DEPENDENCIES[concern])} of the core")
    return None


def sim_rule(module: Module, imported: str) -> Optional[str]:
    if not within(module.name, "followme.sim"):
        return None
    if is_ros(imported):
        return "ROS in the ROS-free simulator"
    if within(imported, "followme.ros", "followme.tools"):
        return "followme.sim uses followme.core only"
    return None


def node_rule(module: Module, imported: str) -> Optional[str]:
    if not matches(module, "followme/ros/*.py") or matches(module, "followme/ros/sim/*"):
        return None
    if imported in TOOL_IMPORT_EXCEPTIONS.get(module.name, set()):
        return None
    if within(imported, "followme.tools", "followme.sim", "followme.ros.sim"):
        return "a product node runs without the offline tools and the simulator"
    return None


def tools_rule(module: Module, imported: str) -> Optional[str]:
    if within(module.name, "followme.tools") or not within(imported, "followme.tools"):
        return None
    if imported in TOOL_IMPORT_EXCEPTIONS.get(module.name, set()):
        return None
    return "followme.tools is run from scripts/, never imported by runtime code"


@pytest.mark.parametrize("rule", [core_rule, sim_rule, node_rule, tools_rule])
def test_layers_import_only_what_they_may(rule):
    found = violations(rule)
    assert not found, f"{rule.__name__}:\n" + "\n".join(found)


def test_the_rules_see_a_violation():
    """The checker itself: a made-up core module importing rospy, the simulator and a tool."""
    source = ("import rospy\nfrom followme.sim import world\n\n"
              "def f():\n    from followme.tools import reid_eval\n")
    fake = Module("followme.core.follower.fake", "followme/core/follower/fake.py", source,
                  ast.parse(source))
    found = [(line, imported, core_rule(fake, imported)) for line, imported in imports(fake)]
    assert [(line, imported) for line, imported, why in found if why] == [
        (1, "rospy"), (2, "followme.sim.world"), (5, "followme.tools.reid_eval")]
    node = Module("followme.ros.fake_node", "followme/ros/fake_node.py", source, ast.parse(source))
    assert (node_rule(node, "followme.tools.dependencies")
            and tools_rule(node, "followme.tools.reid_eval"))
    setup = Module("followme.ros.setup_check_node", "followme/ros/setup_check_node.py", "",
                   ast.parse(""))
    assert (not node_rule(setup, "followme.tools.dependencies")
            and node_rule(setup, "followme.tools.demo"))
    gestures = Module("followme.core.gestures.fake", "followme/core/gestures/fake.py", "",
                      ast.parse(""))
    assert (core_rule(gestures, "followme.core.target.model")
            and not core_rule(gestures, "followme.core.checks"))
    assert all(core_rule(gestures, ros)
               for ros in ("tf2_ros", "followme.msg", "std_srvs.srv", "rospkg"))


def test_every_core_concern_declares_its_core_dependencies():
    concerns = {m.name.split(".")[2] for m in MODULES
                if m.name.count(".") >= 2 and within(m.name, "followme.core")}
    assert concerns == set(CORE_DEPENDENCIES), (
        "CORE_DEPENDENCIES must list exactly the followme.core concerns")


def test_every_folder_of_modules_is_a_package():
    folders = {os.path.dirname(m.path) for m in MODULES}
    missing_init = sorted(f for f in folders
                          if not os.path.isfile(os.path.join(REPO, f, "__init__.py")))
    assert not missing_init, f"not packages (setup.py's find_packages skips them): {missing_init}"


def test_every_package_and_module_has_a_docstring():
    undocumented = [m.path for m in MODULES if not ast.get_docstring(m.tree)]
    assert not undocumented, f"no module docstring: {undocumented}"


def statements(tree: ast.Module) -> int:
    """How many lines of ``tree`` start a statement (docstrings left out)."""
    return len({n.lineno for n in ast.walk(tree) if isinstance(n, ast.stmt)
                and not (isinstance(n, ast.Expr) and isinstance(n.value, ast.Constant)
                         and isinstance(n.value.value, str))})


def test_no_module_is_too_long():
    sizes = sorted(((statements(m.tree), m.path) for m in MODULES), reverse=True)
    too_long = [f"{path}: {count} statements" for count, path in sizes
                if count > MAX_MODULE_STATEMENTS]
    assert not too_long, f"over {MAX_MODULE_STATEMENTS} statements, split by concept: {too_long}"


def _top_level(tree: ast.Module) -> Iterator[ast.stmt]:
    """The module-level statements, through if / try / with blocks."""
    todo = list(tree.body)
    while todo:
        node = todo.pop(0)
        yield node
        if isinstance(node, (ast.If, ast.Try, ast.With)):
            todo += node.body + getattr(node, "orelse", []) + getattr(node, "finalbody", [])
            for handler in getattr(node, "handlers", []):
                todo += handler.body


def _names(module: Module) -> Dict[str, ast.AST]:
    """Top-level name -> the statement that binds it."""
    names = {}
    for node in _top_level(module.tree):
        if isinstance(node, (ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            names[node.name] = node
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            for alias in node.names:
                names[(alias.asname or alias.name).split(".")[0]] = node
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            for target in node.targets if isinstance(node, ast.Assign) else [node.target]:
                for name in ast.walk(target):
                    if isinstance(name, ast.Name):
                        names[name.id] = node
    return names


NAMES = {name: _names(m) for name, m in BY_NAME.items()}


def class_home(module_name: str, name: str, seen: Tuple[str, ...] = ()) -> Optional[str]:
    """The followme module that defines class ``name`` as ``module_name`` sees it, or None
    (not a class, or not from the source tree)."""
    node = NAMES.get(module_name, {}).get(name)
    if isinstance(node, ast.ClassDef):
        return module_name
    if isinstance(node, ast.ImportFrom) and module_name not in seen:
        source = _absolute(BY_NAME[module_name], node)
        for alias in node.names:
            if (alias.asname or alias.name) == name and source in BY_NAME:
                return class_home(source, alias.name, seen + (module_name,))
    return None


def _noqa_f401(module: Module, node: ast.stmt) -> bool:
    lines = module.source.splitlines()[node.lineno - 1:getattr(node, "end_lineno", node.lineno)]
    return any(re.search(r"#\s*noqa(?!:)|#\s*noqa:.*F401", line) for line in lines)


def _all_names(module: Module) -> Set[str]:
    for node in _top_level(module.tree):
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "__all__"
                                                for t in node.targets):
            return {e.value for e in ast.walk(node.value)
                    if isinstance(e, ast.Constant) and isinstance(e.value, str)}
    return set()


def test_no_class_is_re_exported():
    found = []
    for module in MODULES:
        exported = _all_names(module)
        for node in _top_level(module.tree):
            if not isinstance(node, ast.ImportFrom):
                continue
            source = _absolute(module, node)
            for alias in node.names:
                bound = alias.asname or alias.name
                home = class_home(source, alias.name) if source in BY_NAME else None
                if home and home != module.name and (bound in exported or _noqa_f401(module, node)):
                    found.append(f"{module.path}:{node.lineno} re-exports {alias.name} of {home}")
    assert not found, "one import path per class:\n" + "\n".join(found)


def test_classes_are_imported_from_the_module_that_defines_them():
    found = []
    for module in MODULES + SCRIPT_MODULES + TEST_MODULES:
        for node in ast.walk(module.tree):
            if not isinstance(node, ast.ImportFrom) or module.name is None and node.level:
                continue
            source = _absolute(module, node)
            if source not in BY_NAME:
                continue
            for alias in node.names:
                home = class_home(source, alias.name)
                if home and home != source:
                    found.append(f"{module.path}:{node.lineno} imports {alias.name} "
                                 f"from {source}, defined in {home}")
    assert not found, "one import path per class:\n" + "\n".join(found)


def _generated_exists(package: str, name: str) -> bool:
    kind = package.split(".")[1]
    if kind == "msg":
        return os.path.isfile(os.path.join(REPO, "msg", name + ".msg"))
    if kind == "srv":
        base = re.sub(r"(Request|Response)$", "", name)
        return os.path.isfile(os.path.join(REPO, "srv", base + ".srv"))
    return (name.endswith("Config")
            and os.path.isfile(os.path.join(REPO, "cfg", name[:-len("Config")] + ".cfg")))


def unresolved(module: Module) -> List[str]:
    """The followme imports of ``module`` naming a missing module or a name it does not define."""
    found = []
    for node in ast.walk(module.tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "followme" and alias.name not in BY_NAME \
                        and not within(alias.name, *GENERATED):
                    found.append(f"{module.path}:{node.lineno} imports missing module {alias.name}")
        elif isinstance(node, ast.ImportFrom):
            source = _absolute(module, node) if module.name or not node.level else ""
            if source.split(".")[0] != "followme":
                continue
            if source in GENERATED:
                found += [f"{module.path}:{node.lineno}: "
                          f"no {source.split('.')[1]}/ file for {a.name}"
                          for a in node.names if not _generated_exists(source, a.name)]
            elif source not in BY_NAME:
                found.append(f"{module.path}:{node.lineno} imports missing module {source}")
            else:
                found += [f"{module.path}:{node.lineno}: {source} has no {a.name}"
                          for a in node.names
                          if a.name not in NAMES[source] and f"{source}.{a.name}" not in BY_NAME]
    return found


def test_followme_imports_resolve_in_the_source_tree():
    found = [problem for module in MODULES for problem in unresolved(module)]
    assert not found, "\n".join(found)


def test_the_resolver_sees_a_missing_module_and_a_missing_name():
    source = ("from followme.core.perception.reid import make_extractor, nothing_like_this\n"
              "from followme.core.perception import segmentation\nfrom followme.core import gone\n"
              "import followme.core.perception.gone\n"
              "from followme.srv import Calibrate, CalibrateResponse, Nope\n")
    fake = Module(None, "scripts/fake", source, ast.parse(source))
    assert unresolved(fake) == [
        "scripts/fake:1: followme.core.perception.reid has no nothing_like_this",
        "scripts/fake:3: followme.core has no gone",
        "scripts/fake:4 imports missing module followme.core.perception.gone",
        "scripts/fake:5: no srv/ file for Nope",
    ]


def test_manifest_is_format_3_and_matches_the_python_package():
    package = parse_package(os.path.join(REPO, "package.xml"))
    assert package.package_format == 3
    assert package.name == "followme"
    assert package.version == followme.__version__
    run_deps = {d.name for d in package.exec_depends}
    for needed in ("rospy", "tf2_ros", "actionlib", "cv_bridge", "message_filters",
                   "move_base_msgs"):
        assert needed in run_deps


@pytest.mark.parametrize("script", SCRIPT_MODULES, ids=SCRIPTS)
def test_script_is_thin_executable_python_whose_followme_imports_exist(script):
    assert os.access(os.path.join(REPO, script.path), os.X_OK), f"{script.path} is not executable"
    assert script.source.startswith("#!/usr/bin/env python3"), (
        f"{script.path}: catkin_install_python needs python")
    assert ast.get_docstring(script.tree), (
        f"{script.path}: no docstring saying which module it runs")
    assert any(imported.startswith("followme.") for _, imported in imports(script)), \
        f"{script.path} runs no followme module"
    assert not unresolved(script), "\n".join(unresolved(script))
