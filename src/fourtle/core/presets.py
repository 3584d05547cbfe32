"""Named triangles shipped with fourtle (``resources/presets.json``)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

from .errors import InvalidInputError
from .triangle import Triangle


@dataclass(frozen=True)
class Preset:
    name: str
    title: str
    triangle: Triangle


@lru_cache(maxsize=1)
def presets() -> dict[str, Preset]:
    """All presets by name, in file order."""
    text = resources.files("fourtle").joinpath("resources/presets.json").read_text("utf-8")
    out = {}
    for p in json.loads(text)["presets"]:
        name = p["name"]
        if "angles_deg" in p:
            t = Triangle.from_angles(*p["angles_deg"], name=name)
        elif "squared_edges" in p:
            t = Triangle.from_squared_edges(*p["squared_edges"], name=name)
        else:
            t = Triangle.from_vertices(p["vertices"], name=name)
        out[name] = Preset(name, p["title"], t)
    return out


def preset(name: str) -> Triangle:
    """The preset triangle called ``name`` (case-insensitive), or a clear error listing them."""
    table = presets()
    for key, p in table.items():
        if key.lower() == str(name).lower():
            return p.triangle
    raise InvalidInputError(f"Unknown preset {name!r}; choose one of: {', '.join(table)}.")
