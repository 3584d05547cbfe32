"""The rooms of fourtle.gui and what each may import (DESIGN.md layout), with no import cycles.

* the frame (``gui/*.py`` except ``main_window`` and ``launch``): the application, document,
  worker, style, shared items, exporters, dialogs; imports only the frame, core and io;
* ``gui/views/``: one module per view; imports the frame, core and io, never another view;
* ``gui/actions/``: menu and shortcut installers; imports views, the frame, other actions;
* ``gui/figures/``: the paper's figures; imports the frame (style), core and io;
* ``main_window`` imports them all; only ``launch`` imports ``main_window``.

Imports are read from the source (every ``import`` statement, also inside functions), so a
lazy import that would close a cycle is caught too.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

GUI = Path(__file__).resolve().parents[2] / "src" / "fourtle" / "gui"


def module_name(path: Path) -> str:
    rel = path.relative_to(GUI.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return "fourtle." + ".".join(parts)


def imports_of(path: Path) -> set[str]:
    """The fourtle modules ``path`` imports (relative imports resolved)."""
    mod = module_name(path)
    package = mod if path.name == "__init__.py" else mod.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text("utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.startswith("fourtle"):
                out.add(target)
                for alias in node.names:  # `from . import style` names a module
                    out.add(f"{target}.{alias.name}")
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith("fourtle"))
    return out


MODULES = {module_name(p): p for p in GUI.rglob("*.py")}


def gui_imports(mod: str) -> set[str]:
    return {m for m in imports_of(MODULES[mod]) if m in MODULES and m != mod}


def room(mod: str) -> str:
    parts = mod.split(".")
    if len(parts) > 3 and parts[2] in ("views", "actions", "figures"):
        return parts[2]
    if mod in ("fourtle.gui.main_window", "fourtle.gui.launch"):
        return parts[2]
    return "frame"


ALLOWED = {
    "frame": {"frame"},
    "views": {"frame"},
    "actions": {"frame", "views", "actions"},
    "figures": {"frame", "figures"},
    "main_window": {"frame", "views", "actions", "figures"},
    "launch": {"frame", "views", "actions", "main_window"},
}


def test_the_rooms_exist():
    rooms = {room(m) for m in MODULES}
    assert {"frame", "views", "actions", "figures", "main_window", "launch"} <= rooms
    views = {m.rsplit(".", 1)[1] for m in MODULES if room(m) == "views"}
    # a newcomer finds a view's file by its name
    assert {"editor", "shape_editor", "mesh_view", "strip_view", "evolution_view", "bounds_panel",
            "counts_panel", "sequence_panel", "atlas_view", "audit_panel"} <= views


@pytest.mark.parametrize("mod", sorted(MODULES))
def test_each_module_imports_only_what_its_room_may(mod):
    r = room(mod)
    for dep in gui_imports(mod):
        if dep.endswith("__init__") or dep in ("fourtle.gui", "fourtle.gui.views", "fourtle.gui.actions",
                                                "fourtle.gui.figures"):
            continue
        assert room(dep) in ALLOWED[r], f"{mod} ({r}) imports {dep} ({room(dep)})"
        if r == "views" and room(dep) == "views":  # pragma: no cover - excluded above
            raise AssertionError(f"view {mod} imports view {dep}")


def test_no_import_cycles():
    graph = {m: gui_imports(m) for m in MODULES}
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for d in graph[m]:
            if state.get(d) == 1:
                cycle = stack[stack.index(d):] + [d]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if d not in state:
                visit(d)
        stack.pop()
        state[m] = 2

    for m in graph:
        if m not in state:
            visit(m)


def test_only_launch_imports_the_main_window():
    importers = {m for m in MODULES if "fourtle.gui.main_window" in gui_imports(m)}
    assert importers == {"fourtle.gui.launch"}
