"""Reading input files with clear errors.

Every loader of the toolkit reads its file through these helpers, so that a
missing, unreadable, binary, empty or malformed file always ends in one
:class:`~armpa_opt.core.errors.InputError` that names the file and says what
is wrong with it — never a raw ``OSError``, ``UnicodeDecodeError`` or parser
exception.
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path
from typing import Any

from armpa_opt.core.errors import InputError

__all__ = ["check_file", "read_bytes", "read_json", "read_text", "read_toml"]


def check_file(path: str | Path) -> Path:
    """``path`` as a :class:`Path`, if it names an existing regular file.

    Raises:
        InputError: ``"<file>: file does not exist"``, or that it is a folder.
    """
    p = Path(path)
    if p.is_dir():
        raise InputError(f"{p}: is a folder, not a file")
    if not p.is_file():
        raise InputError(f"{p}: file does not exist")
    return p


def read_bytes(path: str | Path) -> bytes:
    """The contents of a file.

    Raises:
        InputError: If the file is missing, a folder or cannot be read.
    """
    p = check_file(path)
    try:
        return p.read_bytes()
    except PermissionError:
        raise InputError(f"{p}: cannot be read (permission denied)") from None
    except OSError as exc:
        raise InputError(f"{p}: cannot be read ({exc.strerror or exc})") from None


def read_text(path: str | Path, *, allow_empty: bool = True) -> str:
    """The contents of a UTF-8 text file (a leading byte-order mark is dropped).

    Args:
        path: The file.
        allow_empty: If false, a file holding only white space is an error.

    Raises:
        InputError: If the file is missing, unreadable, not UTF-8 text, or empty
            when that is not allowed.
    """
    p = Path(path)
    data = read_bytes(p)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(
            f"{p}: not a UTF-8 text file (undecodable byte at offset {exc.start})"
        ) from None
    if "\x00" in text:
        raise InputError(f"{p}: not a text file (it contains NUL bytes)")
    if not allow_empty and not text.strip():
        raise InputError(f"{p}: file is empty")
    return text


def read_toml(path: str | Path) -> dict[str, Any]:
    """The table of a TOML file.

    An empty file is refused (it is almost always a mistake; a file holding
    only comments is a valid, empty configuration).

    Raises:
        InputError: If the file is missing, unreadable, empty or not valid TOML.
    """
    return _parse(path, tomllib.loads, "TOML")


def read_json(path: str | Path) -> Any:
    """The value of a JSON file.

    Raises:
        InputError: If the file is missing, unreadable, empty or not valid JSON.
    """
    return _parse(path, json.loads, "JSON")


def _parse(path: str | Path, loads: Any, kind: str) -> Any:
    """``loads`` of a non-empty text file; a parse failure is an InputError naming ``kind``."""
    p = Path(path)
    text = read_text(p, allow_empty=False)
    try:
        return loads(text)
    except ValueError as exc:  # the decoder's error, or an integer past the digit limit
        raise InputError(f"{p}: not valid {kind} ({exc})") from None
    except RecursionError:
        raise InputError(f"{p}: not valid {kind} (nested too deeply)") from None
