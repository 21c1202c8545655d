"""One escaping rule for text that came from outside (file contents, file names, keys).

Everything auvform prints that a user did not type into the program itself passes through
`escape` before it reaches a terminal, a GitHub Actions log or an XML report. The output

* holds no control character (C0, DEL, C1), no line or paragraph separator, no bidirectional
  override and no lone surrogate: each is shown as a Python-style escape (``\\x01``, ``\\n``,
  ``\\u202e``), so a file cannot move the cursor, retitle the terminal, split a line (nothing
  from a file can start a line with ``::``, which GitHub would read as a workflow command) or
  reorder what is displayed;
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
import unicodedata

__all__ = ["escape", "is_clean"]

_NAMED = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}
_BIDI = frozenset("\u061c\u200e\u200f\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069")
_UNSAFE_CATEGORIES = frozenset({"Cc", "Cs", "Zl", "Zp"})


def _unsafe(ch: str) -> bool:
    if " " <= ch <= "~":  # printable ASCII: the common case, decided without a table lookup
        return False
    return (
        unicodedata.category(ch) in _UNSAFE_CATEGORIES or ch in _BIDI or ch in ("\ufffe", "\uffff")
    )


def _one(ch: str) -> str:
    if ch in _NAMED:
        return _NAMED[ch]
    o = ord(ch)
    if 0xDC80 <= o <= 0xDCFF:  # a byte that was not UTF-8, kept by surrogateescape
        return f"\\x{o - 0xDC00:02x}"
    if o <= 0xFF:
        return f"\\x{o:02x}"
    return f"\\u{o:04x}"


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
    if s.isascii() and s.isprintable():  # fast path: nothing to do
        return s
    return "".join(_one(ch) if _unsafe(ch) else ch for ch in s)


def is_clean(text: str) -> bool:
    """True when `escape` would leave ``text`` unchanged."""
    return not any(_unsafe(ch) for ch in text)
