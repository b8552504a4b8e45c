"""Reading the ``.npz`` files the maps write, with one clear error for a bad file.

A map file is numpy's ``.npz`` (no pickles) with a ``format`` entry naming the map
class. Whatever is wrong with a file (not a zip, truncated, a corrupt member, an
entry missing, of the wrong kind or with values the map refuses) is reported as
one :class:`InputError` naming the file and the fault, never as numpy's or
zipfile's own exceptions.
"""

from __future__ import annotations

import os
import zipfile
import zlib
from typing import Any

import numpy as np

from arm5dof._errors import InputError

__all__ = ["MapFile"]

#: What reading a damaged ``.npz`` can raise, from numpy, zipfile and zlib.
_READ_ERRORS = (ValueError, TypeError, KeyError, EOFError, OSError, zipfile.BadZipFile, zlib.error)


class MapFile:
    """The entries of a map file, read eagerly and checked one by one.

    ``with MapFile(path, "CapabilityMap") as f:`` opens and reads the file;
    ``f.array(...)``, ``f.number(...)``, ``f.text(...)`` return its entries or
    raise an :class:`InputError` naming the file, the entry and the fault.
    """

    def __init__(self, path: str | os.PathLike[str], kind: str) -> None:
        self.name = os.fspath(path)
        self.kind = kind
        self.entries: dict[str, np.ndarray] = {}

    def __enter__(self) -> MapFile:
        not_map = f"not a {self.kind} file (an .npz written by {self.kind}.save)"
        with open(self.name, "rb") as fh:  # np.load leaks its own handle on a broken zip
            try:
                z = np.load(fh, allow_pickle=False)
            except _READ_ERRORS:
                raise self.error(not_map) from None
            if not isinstance(z, np.lib.npyio.NpzFile):
                raise self.error(f"{not_map}; it holds a bare .npy array")
            with z:
                try:
                    self.entries = {k: z[k] for k in z.files}
                except _READ_ERRORS as e:
                    raise self.error(f"damaged entry ({type(e).__name__}: {e})") from None
        fmt = self.entries.get("format")
        if fmt is None or fmt.shape != () or not str(fmt).startswith(f"arm5dof.{self.kind}"):
            raise self.error(not_map)
        return self

    def __exit__(self, *exc: object) -> None:
        self.entries = {}

    def error(self, what: str) -> InputError:
        """An :class:`InputError` about this file."""
        return InputError(f"{self.name}: {what}")

    def _entry(self, key: str) -> np.ndarray:
        if key not in self.entries:
            raise self.error(f"entry {key!r} is missing")
        return self.entries[key]

    def has(self, key: str) -> bool:
        """Whether the file has entry ``key``."""
        return key in self.entries

    def array(self, key: str, kinds: str, ndim: int) -> np.ndarray:
        """Entry ``key``: an ``ndim``-dimensional array whose dtype kind is one of
        ``kinds`` (numpy's letters: ``"iu"`` integers, ``"f"`` floats)."""
        a = self._entry(key)
        if a.ndim != ndim or a.dtype.kind not in kinds:
            raise self.error(
                f"entry {key!r}: expected a {ndim}-D array of kind {kinds!r}, got "
                f"{a.ndim}-D {a.dtype}"
            )
        return np.ascontiguousarray(a)

    def number(self, key: str, kinds: str = "f") -> Any:
        """Entry ``key``: one number of dtype kind ``kinds``, as a Python number."""
        a = self._entry(key)
        if a.shape != () or a.dtype.kind not in kinds:
            raise self.error(f"entry {key!r}: expected one number, got {a.shape} {a.dtype}")
        return a.item()

    def text(self, key: str) -> str:
        """Entry ``key``: one string."""
        a = self._entry(key)
        if a.shape != () or a.dtype.kind != "U":
            raise self.error(f"entry {key!r}: expected a string, got {a.shape} {a.dtype}")
        return str(a)

    def build(self, cls: Any, *args: Any, **kw: Any) -> Any:
        """``cls(*args, **kw)``, its refusal of the values as an error about this file."""
        try:
            return cls(*args, **kw)
        except InputError as e:
            raise self.error(f"bad values: {e}") from None
