"""matplotlib figures of arm5dof results.

matplotlib is imported only when a plot function is called; ``import arm5dof``
never imports it. Every function returns the matplotlib ``Figure`` (drawn into
``ax`` when one is given). Shared sizes and labels: :mod:`arm5dof.plot._style`.
"""

from arm5dof.plot._workspace import reachability, workspace

__all__ = [
    "workspace",
    "reachability",
]
