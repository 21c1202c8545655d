"""Output targets of the commands: checked before the work, written to exactly the path named.

The rule, the same for every command (docs/commands.md, "Outputs"):

* an option that writes one file (``--output``, ``--save``, ``--out``, ``--save-certificate``)
  takes a *file* name whose suffix chooses the format (`REPORT_FORMATS` for ``certify
  --output``: ``.txt``/``.log`` text or GitHub annotations, ``.json``, ``.xml`` JUnit); any
  other suffix, or one that contradicts an explicit ``--format``, is refused;
* an option that writes several files (``--plot``, ``--certificates``) takes a *folder*, which
  is created if missing (never its parents); the files go into it under fixed names
  (``--plot``: ``NAME.png`` and ``NAME.svg``), and a name with a figure suffix
  (``--plot out/plot.png``) is refused rather than made into a folder.

Every failure (a folder, FIFO or device where a file is wanted, a missing parent folder, no
permission, a full device, a closed pipe) becomes one `OutputError` whose message names the
flag and the path; the command prints it on one line and exits 2. Every file is written
atomically (`auvform.safeio.atomic_write`, figures included: `save_figure`).
"""

from __future__ import annotations

import errno
import os
from collections.abc import Callable, Iterable, Mapping
from functools import partial
from pathlib import Path
from typing import IO, Any

__all__ = [
    "FIGURE_FORMATS",
    "REPORT_FORMATS",
    "OutputError",
    "check_dir_target",
    "check_file_target",
    "check_plot_dir",
    "describe_os_error",
    "make_dir",
    "report_format",
    "save_figure",
    "save_npz",
    "write_binary",
    "write_text",
]

REPORT_FORMATS = {
    ".txt": ("text", "github"),
    ".log": ("text", "github"),
    ".json": ("json",),
    ".xml": ("junit",),
}
"""``certify --output``: the formats each suffix holds (the first is the one it chooses)."""

FIGURE_FORMATS = ("png", "svg")
"""Every figure is written in both (``NAME.png`` for a look, ``NAME.svg`` for a paper)."""

_FIGURE_SUFFIXES = (".png", ".svg", ".pdf", ".jpg", ".jpeg", ".eps", ".ps", ".tif", ".tiff")


class OutputError(Exception):
    """An output that cannot be written; ``str()`` is the one-line message."""


def describe_os_error(exc: OSError) -> str:
    """The reason of an OS error in a few words (no errno numbers, no Python wording)."""
    reasons = {
        errno.ENOSPC: "no space left on device",
        errno.EISDIR: "it is a folder",
        errno.ENOENT: "no such folder",
        errno.ENOTDIR: "a parent is not a folder",
        errno.EACCES: "permission denied",
        errno.EPERM: "permission denied",
        errno.EROFS: "read-only file system",
        errno.EPIPE: "the reader closed the pipe",
    }
    return reasons.get(exc.errno or -1, exc.strerror or type(exc).__name__)


def check_file_target(path: Path, flag: str, suffixes: Iterable[str] | None = None) -> Path:
    """Check that ``path`` can be written as a file, before any work is done.

    The parent folder must exist (none is created), ``path`` must not be a folder, and when
    ``suffixes`` is given its suffix must be one of them (so the file written is the file named:
    ``--save out.xlsx`` is refused rather than written as ``out.xlsx.npz``).
    """
    allowed = tuple(suffixes) if suffixes is not None else None
    if allowed is not None and path.suffix.lower() not in allowed:
        raise OutputError(
            f"{flag}: expected a file name ending in {' or '.join(allowed)}, got {str(path)!r}"
        )
    if path.is_dir():
        raise OutputError(f"{flag}: {str(path)!r} is a folder; name a file")
    from auvform.safeio import UnsafeFileError, check_writable_target

    try:
        check_writable_target(path)  # a FIFO or device would block or swallow the output
    except UnsafeFileError as exc:
        raise OutputError(f"{flag}: cannot write {str(path)!r}: it {exc}") from None
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.exists():
        raise OutputError(
            f"{flag}: cannot write {str(path)!r}: folder {str(parent)!r} does not exist"
        )
    if not parent.is_dir():
        raise OutputError(f"{flag}: cannot write {str(path)!r}: {str(parent)!r} is not a folder")
    if path.exists():
        if not os.access(path, os.W_OK):
            raise OutputError(f"{flag}: cannot write {str(path)!r}: permission denied")
    elif not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{flag}: cannot write {str(path)!r}: permission denied")
    return path


def report_format(path: Path, flag: str, given: str | None) -> str:
    """The format of a report written to ``path``: the one its suffix chooses
    (`REPORT_FORMATS`), or ``given`` (an explicit ``--format``) when the suffix holds it.

    Raises `OutputError` for another suffix, or one that contradicts ``given`` (``-o r.xml``
    with ``-f text`` would be text in a file named as XML)."""
    suffix = path.suffix.lower()
    if suffix not in REPORT_FORMATS:
        names = ", ".join(REPORT_FORMATS)
        raise OutputError(
            f"{flag}: expected a file name ending in {names} (the suffix chooses the format), "
            f"got {str(path)!r}"
        )
    held = REPORT_FORMATS[suffix]
    if given is None:
        return held[0]
    if given not in held:
        want = next(s for s, f in REPORT_FORMATS.items() if given in f)
        raise OutputError(
            f"{flag}: {str(path)!r} names a {held[0]} file ({suffix}) but --format is {given}: "
            f"name a {want} file or leave out --format"
        )
    return given


def check_plot_dir(path: Path, flag: str = "--plot") -> Path:
    """`check_dir_target` for a folder of figures, refusing a figure's file name: ``--plot
    out/plot.png`` would otherwise become a folder named ``plot.png``."""
    if path.suffix.lower() in _FIGURE_SUFFIXES and not path.is_dir():
        raise OutputError(
            f"{flag}: {str(path)!r} is a file name, but {flag} names a folder (the figures go "
            f"into it as NAME.png and NAME.svg): give {str(path.parent / path.stem)!r} or "
            f"{str(path.parent) + '/'!r}"
        )
    return check_dir_target(path, flag)


def save_figure(
    fig: Any,
    folder: Path,
    stem: str,
    formats: Iterable[str] = FIGURE_FORMATS,
    flag: str = "--plot",
    **kwargs: Any,
) -> list[Path]:
    """Write a matplotlib figure as ``folder/stem.png`` and ``folder/stem.svg`` (`FIGURE_FORMATS`),
    each atomically; ``kwargs`` go to ``savefig``. Returns the paths written."""
    import io

    paths = []
    for ext in formats:
        buf = io.BytesIO()
        fig.savefig(buf, format=ext, **kwargs)
        p = folder / f"{stem}.{ext}"
        _write(p, flag, "wb", partial(_copy, buf.getvalue()))
        paths.append(p)
    return paths


def _copy(data: bytes, fh: IO[bytes]) -> None:
    fh.write(data)


def make_dir(path: Path, flag: str) -> Path:
    """Create the folder named (checked by `check_dir_target`), never its parents."""
    try:
        path.mkdir(exist_ok=True)
    except OSError as exc:
        raise OutputError(
            f"{flag}: cannot create folder {str(path)!r}: {describe_os_error(exc)}"
        ) from None
    return path


def check_dir_target(path: Path, flag: str) -> Path:
    """Check that ``path`` is an existing writable folder or can be created as one (not its
    parents)."""
    if path.exists():
        if not path.is_dir():
            raise OutputError(f"{flag}: {str(path)!r} exists and is not a folder")
        if not os.access(path, os.W_OK | os.X_OK):
            raise OutputError(f"{flag}: cannot write into {str(path)!r}: permission denied")
        return path
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise OutputError(
            f"{flag}: cannot create folder {str(path)!r}: {str(parent)!r} does not exist"
        )
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{flag}: cannot create folder {str(path)!r}: permission denied")
    return path


def _write(path: Path, flag: str, mode: str, body: Callable[[IO[Any]], object]) -> None:
    """Write through ``body`` into memory, then to ``path`` atomically (`auvform.safeio`: a
    temporary file in the same folder renamed over it; a symbolic link at ``path`` is replaced,
    never written through; a FIFO or device is refused)."""
    import io

    from auvform.safeio import UnsafeFileError, atomic_write

    buf = io.BytesIO()
    if "b" in mode:
        body(buf)
    else:
        text = io.TextIOWrapper(buf, encoding="utf-8", newline="")
        body(text)
        text.flush()
        text.detach()
    try:
        atomic_write(path, buf.getvalue())
    except UnsafeFileError as exc:
        raise OutputError(f"{flag}: cannot write {str(path)!r}: it {exc}") from None
    except OSError as exc:
        raise OutputError(f"{flag}: cannot write {str(path)!r}: {describe_os_error(exc)}") from None


def write_text(path: Path, text: str, flag: str) -> None:
    """Write ``text`` (with a final newline) to exactly ``path``."""
    data = text if text.endswith("\n") else text + "\n"
    _write(path, flag, "w", lambda fh: fh.write(data))


def write_binary(path: Path, body: Callable[[IO[bytes]], object], flag: str) -> None:
    """Write a binary file through ``body(fh)`` to exactly ``path``."""
    _write(path, flag, "wb", body)


def save_npz(path: Path, arrays: Mapping[str, Any], flag: str) -> None:
    """``numpy.savez`` to exactly ``path`` (numpy appends ``.npz`` to a name; a handle it does
    not touch)."""
    import numpy as np

    write_binary(path, lambda fh: np.savez(fh, **arrays), flag)
