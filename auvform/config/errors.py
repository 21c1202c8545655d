"""Errors of the fleet loader (part of `auvform.config`, which re-exports them).

`ConfigError` names ``file:line:column: key: message``; `OptionError` is a bad value from
outside the file (a command-line option, an API argument) and names the option instead.
"""

from __future__ import annotations

from collections.abc import Sequence

from auvform.report.escape import escape as _escape


class ConfigError(ValueError):
    """Invalid fleet file: carries the file, line and column (1-based, or None) and key path.

    The position is that of the key (``alpha:``) or list item (``[5, 1]``) concerned, or of
    the character YAML could not read. ``str(error)`` is ``file:line:column: key: message``
    (``file:line: …`` or ``file: …`` when less is known) with every part escaped
    (`auvform.report.escape.escape`), so it is always one printable line.
    """

    def __init__(
        self, file: str, line: int | None, key: str, message: str, column: int | None = None
    ) -> None:
        self.file = file
        self.line = line
        self.column = column if line is not None else None
        self.key = key
        self.message = message
        self.errors: tuple[ConfigError, ...] = (self,)
        self.truncated = False
        super().__init__(str(self))

    @classmethod
    def several(cls, errors: Sequence[ConfigError], truncated: bool = False) -> ConfigError:
        """The first of ``errors`` carrying all of them (``errors``, in file order of finding):
        what the loader raises when a file has more than one independent problem. ``str()``
        stays the first one's line; ``truncated`` says the loader stopped at `MAX_ERRORS`."""
        found: dict[int, ConfigError] = {}  # by identity: an aggregate lists itself first
        for many in errors:
            for e in many.errors:
                found.setdefault(id(e), e)
        flat = tuple(found.values())
        first = flat[0]  # a fresh error object of this load: it takes the list along
        first.errors = flat
        first.truncated = truncated or any(e.truncated for e in errors)
        return first

    def lines(self) -> list[str]:
        """Every problem as one ``file:line:column: key: message`` line (the first is
        ``str(self)``), and a last line when the loader stopped at `MAX_ERRORS`."""
        out = [str(e) for e in self.errors]
        if self.truncated:
            out.append(f"{_escape(self.file)}: stopped after {len(self.errors)} errors")
        return out

    @property
    def source(self) -> str:
        """Where the bad value came from: the file name, or an option such as ``--duration``."""
        return self.file

    def __str__(self) -> str:
        where = _escape(self.file)
        if self.line is not None:
            where += f":{self.line}"
            if self.column is not None:
                where += f":{self.column}"
        key = f" {_escape(self.key)}:" if self.key else ""
        return f"{where}:{key} {_escape(self.message)}"


class OptionError(ConfigError):
    """Invalid value given outside the file: a command-line option or an API argument.

    ``source`` (and ``file``, for code that reads ConfigError fields) is the option's name,
    e.g. ``--duration``; ``str(error)`` is ``--duration: message``.
    """

    def __init__(self, option: str, message: str) -> None:
        self.option = option
        super().__init__(option, None, "", message)

    def __str__(self) -> str:
        return f"{_escape(self.option)}: {_escape(self.message)}"
