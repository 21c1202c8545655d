"""One escaping rule for text that came from outside (file contents, file names, keys).

Everything auvform prints that a user did not type into the program itself passes through
`escape` before it reaches a terminal, a GitHub Actions log or an XML report. The output

* holds only characters Python calls printable (`str.isprintable`: no control character, no
  line or paragraph separator, no format character such as a bidirectional override or a
  zero-width space, no lone surrogate, no unassigned or private-use code point, no space but
  U+0020): every other one is shown as a Python-style escape (``\\x01``, ``\\n``,
  ``\\u202e``), so a file cannot move the cursor, retitle the terminal, split a line (nothing
  from a file can start a line with ``::``, which GitHub would read as a workflow command),
  hide text or reorder what is displayed;
* shows the bytes of a file name that is not valid UTF-8 as ``\\xNN``: Python decodes such
  names with ``surrogateescape`` (U+DC80..U+DCFF), and `escape` maps those back;
* consists only of characters allowed by XML 1.0 (U+FFFE and U+FFFF are escaped too), so any
  output built from it is well-formed once ``&``, ``<`` and ``"`` are quoted (ElementTree does);
* is a fixed point: ``escape(escape(s)) == escape(s)`` (backslashes are left as they are, so
  Windows paths stay readable).

Example
-------
>>> escape("k\\x01\\x1b]0;pwned\\x07\\n::error::injected")
'k\\\\x01\\\\x1b]0;pwned\\\\x07\\\\n::error::injected'
>>> escape(b"caf\\xe9.yaml")
'caf\\\\xe9.yaml'
"""

from __future__ import annotations

import os

__all__ = ["escape", "is_clean"]

_NAMED = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}


def _unsafe(ch: str) -> bool:
    # U+FFFE and U+FFFF (not XML characters) are unassigned, hence not printable
    return not ch.isprintable()


def _one(ch: str) -> str:
    if ch in _NAMED:
        return _NAMED[ch]
    o = ord(ch)
    if 0xDC80 <= o <= 0xDCFF:  # a byte that was not UTF-8, kept by surrogateescape
        return f"\\x{o - 0xDC00:02x}"
    if o <= 0xFF:
        return f"\\x{o:02x}"
    return f"\\u{o:04x}" if o <= 0xFFFF else f"\\U{o:08x}"


def escape(text: str | bytes | os.PathLike[str]) -> str:
    """Return ``text`` with every unsafe character written as a visible escape.

    Parameters
    ----------
    text
        A string, a path, or raw bytes (decoded as UTF-8; bytes that are not UTF-8 become
        ``\\xNN``).

    Returns
    -------
    str
        One line of printable text (see the module docstring for the guarantees).
    """
    if isinstance(text, bytes):
        s = text.decode("utf-8", "surrogateescape")
    elif isinstance(text, str):
        s = text
    else:
        s = os.fspath(text)
    if s.isprintable():  # fast path: nothing to do
        return s
    return "".join(_one(ch) if _unsafe(ch) else ch for ch in s)


def is_clean(text: str) -> bool:
    """True when `escape` would leave ``text`` unchanged."""
    return not any(_unsafe(ch) for ch in text)
