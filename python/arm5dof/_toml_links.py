"""The link description of a TOML arm: link names, shapes, named configurations
and disabled collision pairs, written by :meth:`arm5dof.Arm.to_toml` and read
back by :meth:`arm5dof.Arm.from_toml` (radians and the arm's length unit)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from arm5dof import _core
from arm5dof._errors import ArmDefinitionError

__all__ = ["KEYS", "links_from_toml", "links_to_toml"]

#: The top-level keys of this part of a TOML arm.
KEYS = frozenset(
    {"link_names", "visuals", "collisions", "named_configurations", "disabled_collision_pairs"}
)

_SHAPE_FIELDS = ("size", "radius", "length", "filename", "scale", "rgba", "name")


def _shape_lines(
    table: str, s: Any, vec: Callable[[Any], str], text: Callable[[str], str]
) -> list[str]:
    lines = ["", f"[[{table}]]", f"link = {text(s.link)}", f"frame = {s.frame}",
             f"kind = {text(s.kind)}",
             "origin = [" + ", ".join(vec(r) for r in s.origin) + "]"]  # fmt: skip
    for key in _SHAPE_FIELDS:
        v = getattr(s, key)
        if v is None:
            continue
        if isinstance(v, str):
            lines.append(f"{key} = {text(v)}")
        elif isinstance(v, float):
            lines.append(f"{key} = {v!r}")
        else:
            lines.append(f"{key} = {vec(v)}")
    return lines


def links_to_toml(arm: Any, vec: Callable[[Any], str], text: Callable[[str], str]) -> list[str]:
    """The TOML lines of ``arm``'s link description (``vec`` writes a vector,
    ``text`` a string); top-level keys first, then the tables."""
    top = [f"link_names = [{', '.join(text(n) for n in arm.link_names)}]"]
    pairs = arm.disabled_collision_pairs
    if pairs:
        top.append(
            "disabled_collision_pairs = ["
            + ", ".join("[" + ", ".join(text(x) for x in p) + "]" for p in pairs)
            + "]"
        )
    tables: list[str] = []
    named = arm.named_configurations
    if named:
        tables += ["", "[named_configurations]"]
        tables += [f"{text(k)} = {vec(q)}" for k, q in named.items()]
    for table in ("visuals", "collisions"):
        for s in getattr(arm, table):
            tables += _shape_lines(table, s, vec, text)
    return top + tables


def links_from_toml(doc: dict[str, Any]) -> dict[str, Any]:
    """The ``Arm(...)`` keywords of a TOML arm's link description."""
    out: dict[str, Any] = {}
    for table in ("visuals", "collisions"):
        if table in doc:
            items = doc[table]
            if not isinstance(items, list):
                raise ArmDefinitionError(f"{table}: expected [[{table}]] tables")
            shapes = []
            for i, t in enumerate(items):
                try:
                    shapes.append(_core.LinkShape(**t))
                except TypeError as exc:
                    raise ArmDefinitionError(f"{table}[{i}]: {exc}") from None
            out[table] = shapes
    if "named_configurations" in doc:
        named = doc["named_configurations"]
        if not isinstance(named, dict):
            raise ArmDefinitionError("named_configurations: expected a table name = [values]")
        out["named_configurations"] = {k: np.asarray(v, dtype=float) for k, v in named.items()}
    for key in ("link_names", "disabled_collision_pairs"):
        if key in doc:
            out[key] = [tuple(p) for p in doc[key]] if key.startswith("disabled") else doc[key]
    return out
