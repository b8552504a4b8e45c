"""Files a command reads and writes: poses, maps, outputs checked before the work starts."""

from __future__ import annotations

import argparse
import io
import os
import tempfile
from typing import Any

import numpy as np

from arm5dof.cli._args import UsageError
from arm5dof.plot._style import DPI


def read_pose(path: str) -> np.ndarray:
    """``--pose-file``: a 4x4 transform from ``.npy`` or text (checked by the IK)."""
    try:
        if path.endswith(".npy"):
            t = np.load(path, allow_pickle=False)
        else:
            with open(path, encoding="utf-8") as fh:
                t = np.loadtxt(io.StringIO(fh.read().replace(",", " ")), ndmin=2)
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise UsageError(f"--pose-file: cannot read a 4x4 transform from {path!r}: {exc}") from None
    if np.shape(t) != (4, 4):
        raise UsageError(
            f"--pose-file: expected a 4x4 transform in {path!r}, got shape {np.shape(t)}"
        )
    return np.asarray(t, dtype=float)


def read_poses(path: str, degrees: bool) -> np.ndarray:
    """``--poses``: ``(K, 4, 4)`` poses from rows of 6 (X Y Z RX RY RZ) or 16 values."""
    from scipy.spatial.transform import Rotation

    try:
        with open(path, encoding="utf-8") as fh:
            rows = np.loadtxt(io.StringIO(fh.read().replace(",", " ")), ndmin=2, comments="#")
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise UsageError(f"--poses: cannot read poses from {path!r}: {exc}") from None
    if rows.shape[0] < 2 or rows.shape[1] not in (6, 16):
        raise UsageError(
            f"--poses: expected at least 2 rows of 6 (X Y Z RX RY RZ) or 16 values "
            f"(a 4x4 row by row) in {path!r}, got shape {rows.shape}"
        )
    if rows.shape[1] == 16:
        return rows.reshape(-1, 4, 4)
    out = np.tile(np.eye(4), (rows.shape[0], 1, 1))
    out[:, :3, 3] = rows[:, :3]
    rv = np.radians(rows[:, 3:]) if degrees else rows[:, 3:]
    out[:, :3, :3] = Rotation.from_rotvec(rv).as_matrix()
    return out


def read_map(path: str) -> Any:
    from arm5dof import Arm5dofError, CapabilityMap, ReachabilityMap

    try:
        return ReachabilityMap.load(path)
    except Arm5dofError:
        return CapabilityMap.load(path)


def check_npz_out(path: str) -> None:
    """``--out``: a ``.npz`` file that can be written."""
    if not path.endswith(".npz"):
        raise UsageError(f"--out: expected a file name ending in .npz, got {path!r}")
    check_writable("--out", path)


def check_plot_out(path: str | None) -> None:
    """``--plot``: an image file matplotlib can write (by its extension) and that can
    be written."""
    if path is None:
        return
    from matplotlib.backend_bases import FigureCanvasBase

    kinds = FigureCanvasBase.get_supported_filetypes()
    if os.path.splitext(path)[1].lstrip(".").lower() not in kinds:
        raise UsageError(
            f"--plot: expected an image file name ending in one of "
            f"{', '.join('.' + k for k in sorted(kinds))}, got {path!r}"
        )
    check_writable("--plot", path)


def check_writable(name: str, path: str) -> None:
    """Refuses, before any work, a file ``path`` that cannot be written: tried by
    opening it (an existing file is not truncated; a new one is removed again)."""
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise UsageError(f"{name}: directory {folder!r} does not exist")
    if os.path.isdir(path):
        raise UsageError(f"{name}: {path!r} is a directory, expected a file name")
    try:
        if os.path.exists(path):
            open(path, "r+b").close()
        else:
            open(path, "xb").close()
            os.remove(path)
    except OSError as exc:
        raise UsageError(f"{name}: cannot write {path!r}: {exc.strerror}") from None


def check_dir_out(path: str) -> None:
    """``paper --out``: a directory that exists or can be made, and written into."""
    if os.path.exists(path) and not os.path.isdir(path):
        raise UsageError(f"--out: {path!r} exists and is not a directory")
    where = os.path.abspath(path)
    while not os.path.exists(where):  # the directory the output's folders are made in
        where = os.path.dirname(where)
    if not os.path.isdir(where):
        raise UsageError(f"--out: cannot make {path!r}: {where!r} is not a directory")
    try:
        tempfile.TemporaryFile(dir=where).close()
    except OSError as exc:
        raise UsageError(f"--out: cannot write in {where!r}: {exc.strerror}") from None


def save_npz(
    path: str, arrays: dict[str, Any], name: str, out: np.ndarray, chunks: Any, bar: Any
) -> None:
    """Writes ``arrays`` and ``out`` (filled from ``chunks`` as they come) to an
    uncompressed ``.npz`` that ``numpy.load`` reads; ``bar(k)`` after each chunk.

    Uncompressed on purpose: tool positions compress to ~93 % at a hundred times the
    time of writing them.
    """
    import zipfile

    fmt = np.lib.format
    with zipfile.ZipFile(path, "w", zipfile.ZIP_STORED, allowZip64=True) as zf:
        for key, a in arrays.items():
            with zf.open(f"{key}.npy", "w") as fh:
                fmt.write_array(fh, np.ascontiguousarray(a), allow_pickle=False)
        with zf.open(f"{name}.npy", "w", force_zip64=True) as fh:
            fmt.write_array_header_1_0(fh, fmt.header_data_from_array_1_0(out))
            for chunk in chunks:
                block = out[chunk.start : chunk.stop]
                block[...] = chunk.points
                fh.write(block.data)
                bar(len(block))


def write_map(m: Any, args: argparse.Namespace, figure: str, summary: str) -> int:
    """Saves a map to ``--out``, prints it and ``summary`` (unless ``--quiet``) and
    draws the figure ``arm5dof.plot.<figure>`` to ``--plot``; the exit status."""
    m.save(args.out)
    if not args.quiet:
        print(repr(m))
        print(f"{summary}{args.out}")
    if args.plot:
        import arm5dof.plot as P

        getattr(P, figure)(m).savefig(args.plot, dpi=DPI)
    return 0
