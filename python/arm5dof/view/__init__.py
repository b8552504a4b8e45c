"""The browser viewer: see the arm, move its joints, drag its tool and watch it follow.

Built on viser (``pip install "arm5dof[viewer]"``), imported only when a viewer is
made: ``import arm5dof`` and ``import arm5dof.view`` stay light. This module is
callable: ``arm5dof.view(arm)`` is :func:`view`.
"""

from __future__ import annotations

import sys
import types
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from arm5dof.view._paper import paper_view
    from arm5dof.view._viewer import Viewer

from arm5dof.view._open import INSTALL_HINT, view, viewer_class

__all__ = ["view", "paper_view", "Viewer", "INSTALL_HINT"]


def __getattr__(name: str) -> Any:
    """``Viewer`` (with viser) and ``paper_view``, imported on first access."""
    if name == "Viewer":
        return viewer_class()
    if name == "paper_view":
        from arm5dof.view._paper import paper_view

        return paper_view
    raise AttributeError(f"module 'arm5dof.view' has no attribute {name!r}")


class _CallableModule(types.ModuleType):
    """This module's type: calling it calls :func:`view`."""

    def __call__(self, *args: Any, **kwargs: Any) -> Viewer:
        return view(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
