"""Reading the project's JSON files (designs, axles) safely: what is read, and how much.

A file is read only if it is a regular file (a FIFO, a device or a directory is refused
before it is opened, and the file is opened non-blocking and checked again), of at most
:data:`MAX_DESIGN_BYTES`; its text is parsed only if it nests at most
:data:`MAX_JSON_DEPTH` levels, has no byte order mark and no duplicate key.  Every
refusal is a ``ValueError`` that starts with the file's name.
"""

from __future__ import annotations

import json
import os
import re
import stat
from pathlib import Path
from typing import Any

#: The largest design file read, and the largest design text parsed (characters): a
#: design is about 1 kB; 1 MiB leaves room for long names and whitespace and bounds the
#: time and memory a hostile file can take.
MAX_DESIGN_BYTES = 1 << 20
#: The deepest nesting of ``[`` and ``{`` a design text may have: a design nests three
#: levels (object, hardpoints, [x, y, z]); deeper text is refused before it is parsed, so
#: a hostile file cannot exhaust the parser's recursion.
MAX_JSON_DEPTH = 8


def parse_json_text(text: str, source: str, what: str = "design file") -> Any:
    """Parse the text of a design (or axle) file, with the limits checked before parsing:
    at most :data:`MAX_DESIGN_BYTES` characters and :data:`MAX_JSON_DEPTH` levels of nesting;
    no byte order mark, no duplicate key (NaN/Infinity literals parse as floats, which
    the number checks then refuse naming their key).  ``ValueError`` starts with ``source``."""
    if not isinstance(text, str):
        raise TypeError(f"{source}: the {what.split()[0]} text must be a str, got {type(text).__name__}")
    if len(text) > MAX_DESIGN_BYTES:
        raise ValueError(f"{source}: {len(text)} characters; a {what} may have at most {MAX_DESIGN_BYTES} "
                         "(dws_nb.jsonfile.MAX_DESIGN_BYTES; a design is about 1 kB)")
    if text.startswith("\ufeff"):
        raise ValueError(f"{source}: starts with a byte order mark (U+FEFF); save the file as UTF-8 without BOM")
    depth = _nesting_depth(text)
    if depth > MAX_JSON_DEPTH:
        raise ValueError(f"{source}: nested more than {MAX_JSON_DEPTH} levels deep ([ and {{); a design nests 3 "
                         "(dws_nb.jsonfile.MAX_JSON_DEPTH)")
    try:
        return json.loads(text, object_pairs_hook=pairs_no_duplicates, parse_constant=float)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{source}: not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}") from None
    except (ValueError, RecursionError) as exc:  # a duplicate key, an integer of over 4300 digits
        raise ValueError(f"{source}: {exc}") from None


_JSON_STRING = re.compile(r'"(?:[^"\\]|\\.)*"')
_JSON_BRACKET = re.compile(r"[\[\]{}]")


def _nesting_depth(text: str) -> int:
    """The deepest nesting of ``[``/``{`` outside strings, counted up to just past
    :data:`MAX_JSON_DEPTH` (linear time, no recursion)."""
    depth = deepest = 0
    for m in _JSON_BRACKET.finditer(_JSON_STRING.sub('""', text)):
        depth += 1 if m.group() in "[{" else -1
        if depth > deepest:
            deepest = depth
            if deepest > MAX_JSON_DEPTH:
                break
    return deepest


def pairs_no_duplicates(pairs: list[tuple[str, Any]]) -> dict:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise ValueError(f"{k}: duplicate key")
        out[k] = v
    return out


def read_text_file(path: str | os.PathLike, what: str = "design") -> str:
    """The UTF-8 text of a regular file of at most :data:`MAX_DESIGN_BYTES`, else ``ValueError``.

    A FIFO, a device or a directory is refused before it is opened (and the file is opened
    non-blocking and checked again, so one swapped in meanwhile cannot block the reader).
    """
    p = Path(path)
    data = _read_regular_file(p, MAX_DESIGN_BYTES, what)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{p}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None


def _file_kind(mode: int) -> str:
    for test, kind in ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return kind
    return "not a regular file"


def _read_regular_file(p: Path, max_bytes: int, what: str = "design") -> bytes:
    """The bytes of the regular file ``p`` (at most ``max_bytes``), else ``ValueError``."""
    def check(st: os.stat_result) -> None:
        if not stat.S_ISREG(st.st_mode):
            raise ValueError(f"{p}: is {_file_kind(st.st_mode)}, not a regular file; a {what} is read from a file")
        if st.st_size > max_bytes:
            raise ValueError(f"{p}: {st.st_size} bytes; a {what} file may have at most {max_bytes} "
                             "(dws_nb.jsonfile.MAX_DESIGN_BYTES; a design is about 1 kB)")

    check(os.stat(p))
    fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0))
    with os.fdopen(fd, "rb") as f:
        check(os.fstat(fd))
        data = f.read(max_bytes + 1)
    if len(data) > max_bytes:  # it grew while being read
        raise ValueError(f"{p}: more than {max_bytes} bytes; a {what} file may have at most {max_bytes}")
    return data


def unknown_keys(section: str, given, allowed, errors: list[str], what: str = "unknown key") -> None:
    """Record every key of ``given`` not in ``allowed`` as ``section.key: what (allowed: ...)``."""
    for key in given:
        if key not in allowed:
            errors.append(f"{section}.{key}: {what} (allowed: {', '.join(allowed)})")
