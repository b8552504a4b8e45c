"""Robot description files as found: URDF text in any encoding, xacro, SRDF.

Turns what :meth:`arm5dof.Arm.from_urdf` is given into the core's reader's input
(``_core.read_urdf_arm``): the XML text decoded as XML says (a byte-order mark,
UTF-16, an ``encoding=`` declaration; UTF-8 otherwise), xacro files expanded with
``xacrodoc`` (the ``xacro`` extra), the SRDF read as text, mesh packages found
through ``package_dirs`` (as Pinocchio names them) and the file's folder.
"""

from __future__ import annotations

import codecs
import os
import re
from collections.abc import Mapping, Sequence
from typing import Any

from arm5dof import _core
from arm5dof._errors import ArmDefinitionError, InputTypeError

__all__ = ["decode_xml", "read_description", "urdf_arm_kwargs"]

_DECLARED = re.compile(rb"""^<\?xml[^>]*encoding\s*=\s*["']([A-Za-z0-9._-]+)["']""")


def decode_xml(data: bytes, where: str) -> str:
    """The text of an XML document's bytes, decoded as XML 1.0 (appendix F) says:
    a byte-order mark, else UTF-16 recognised by its first ``<``, else the
    ``encoding`` of the XML declaration, else UTF-8."""
    for bom, codec in ((codecs.BOM_UTF8, "utf-8"), (codecs.BOM_UTF16_LE, "utf-16-le"),
                       (codecs.BOM_UTF16_BE, "utf-16-be")):  # fmt: skip
        if data.startswith(bom):
            return _decode(data[len(bom) :], codec, where)
    if data[:2] == b"<\x00":
        return _decode(data, "utf-16-le", where)
    if data[:2] == b"\x00<":
        return _decode(data, "utf-16-be", where)
    declared = _DECLARED.match(data.lstrip())
    codec = declared.group(1).decode("ascii") if declared else "utf-8"
    if codec.lower().replace("-", "") in ("utf16", "ucs2"):
        codec = "utf-8"  # declared UTF-16 but written as bytes without one: read as UTF-8
    return _decode(data, codec, where)


def _decode(data: bytes, codec: str, where: str) -> str:
    try:
        return data.decode(codec)
    except LookupError:
        raise ArmDefinitionError(
            f"{where}: the XML declaration names the encoding {codec!r}, which Python does not know"
        ) from None
    except UnicodeDecodeError as exc:
        raise ArmDefinitionError(
            f"{where}: not {codec} text (byte {exc.start} cannot be decoded); "
            'save it as UTF-8 or declare its encoding in <?xml ... encoding="..."?>'
        ) from None


def _is_text(source: Any) -> bool:
    return isinstance(source, str) and source.lstrip("\ufeff \t\r\n").startswith("<")


def read_description(source: Any, what: str) -> tuple[str, str, str | None]:
    """``(text, where, folder)`` of an XML description given as text or as a path;
    ``what`` names the kind of file in messages (``"URDF"``, ``"SRDF"``)."""
    if _is_text(source):
        return source.lstrip("\ufeff"), f"{what.lower()} text", None
    if not isinstance(source, (str, bytes, os.PathLike)):
        raise InputTypeError(
            f"source: expected a path to a {what} file or the {what} text (a str), "
            f"got {type(source).__name__}"
        )
    p = os.fsdecode(os.fspath(source))
    try:
        with open(p, "rb") as fh:
            data = fh.read()
    except OSError as exc:
        raise ArmDefinitionError(f"{p}: cannot read the {what} file: {exc.strerror}") from None
    return decode_xml(data, p), p, os.path.dirname(os.path.abspath(p))


def _package_dirs(package_dirs: Any) -> list[str]:
    if package_dirs is None:
        return []
    if isinstance(package_dirs, (str, os.PathLike)):
        package_dirs = [package_dirs]
    if not isinstance(package_dirs, Sequence):
        raise InputTypeError(
            "package_dirs: expected a folder or a list of folders, "
            f"got {type(package_dirs).__name__}"
        )
    return [os.fsdecode(os.fspath(d)) for d in package_dirs]


def expand_xacro(path: str, args: Mapping[str, Any] | None, package_dirs: list[str]) -> str:
    """The URDF text of the xacro file ``path`` expanded with ``args`` (xacro's
    ``name:=value`` arguments), packages found in ``package_dirs`` and above the
    file."""
    try:
        from xacrodoc import XacroDoc, packages
    except ImportError:
        raise ArmDefinitionError(
            f"{path}: a xacro file needs the xacro extra to expand it: "
            "pip install 'arm5dof[xacro]' (or expand it with `xacro` and load the URDF)"
        ) from None
    if args is not None and not isinstance(args, Mapping):
        raise InputTypeError(
            f"xacro_args: expected a mapping name -> value, got {type(args).__name__}"
        )
    if package_dirs:
        packages.look_in(package_dirs)
    try:
        doc = XacroDoc.from_file(path, subargs={k: str(v) for k, v in (args or {}).items()})
        return str(doc.to_urdf_string())
    except Exception as exc:  # xacro's own errors: no common base class
        raise ArmDefinitionError(f"{path}: cannot expand the xacro file: {exc}") from None


def urdf_arm_kwargs(
    source: Any,
    *,
    base_link: Any,
    tip_link: Any,
    package_dirs: Any,
    xacro_args: Any,
    srdf: Any,
    group: Any,
) -> tuple[dict[str, Any], str]:
    """The keywords of ``Arm(...)`` for a URDF (or xacro) ``source``, and its
    ``<robot name>``."""
    dirs = _package_dirs(package_dirs)
    folder: str | None
    is_xacro = isinstance(source, (str, os.PathLike)) and not _is_text(source)
    if is_xacro and os.fsdecode(os.fspath(source)).endswith(".xacro"):
        where = os.fsdecode(os.fspath(source))
        text, folder = (
            expand_xacro(where, xacro_args, dirs),
            os.path.dirname(os.path.abspath(where)),
        )
    else:
        if xacro_args is not None:
            raise ArmDefinitionError(
                "xacro_args: only a .xacro file takes xacro arguments; this source is URDF"
            )
        text, where, folder = read_description(source, "URDF")
    srdf_text: str | None = None
    srdf_where = ""
    if srdf is not None:
        srdf_text, srdf_where, _ = read_description(srdf, "SRDF")
    elif group is not None:
        raise ArmDefinitionError("group: a planning group needs an SRDF: give srdf= too")
    try:
        kw = _core.read_urdf_arm(
            text,
            base_link=base_link,
            tip_link=tip_link,
            folder=folder,
            package_dirs=dirs,
            srdf=srdf_text,
            group=group,
        )
    except ArmDefinitionError as exc:
        message = str(exc).removeprefix("urdf: ")
        if message.startswith("srdf: "):
            raise ArmDefinitionError(f"{srdf_where}: {message.removeprefix('srdf: ')}") from None
        raise ArmDefinitionError(f"{where}: {message}") from None
    robot = kw.pop("robot_name")
    kw.pop("base_link")
    kw.pop("tip_link")
    return kw, robot
