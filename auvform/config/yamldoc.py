"""The YAML layer of the loader: compose nodes with PyYAML, walk them into plain values.

Untagged nodes are marked by the resolver (`_Loader`) so that explicit tags are refused; the
walk (`_Doc`) bounds the number of nodes (alias bombs), refuses duplicate keys, reads every
plain scalar that looks like a number as a number, and records each key's line and column.
`_compose` turns YAML's errors into messages with a position. Part of `auvform.config`.
"""

from __future__ import annotations

import math
import re
from typing import Any

import yaml

from auvform.config.errors import ConfigError
from auvform.decimals import MAX_EXPONENT, as_written, exponent_in_range
from auvform.limits import MAX_ERRORS, MAX_NODES

# --------------------------------------------------------------------------- YAML layer

_INT = re.compile(r"^[-+]?[0-9]+$")
_FLOAT = re.compile(r"^[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?$")
_INF = re.compile(r"^[-+]?\.(?:inf|Inf|INF)$")
_NAN = re.compile(r"^\.(?:nan|NaN|NAN)$")
_BOOL = {"true": True, "false": False, "yes": True, "no": False, "on": True, "off": False}
_NULL = {"", "~", "null", "Null", "NULL"}
_STD = "tag:yaml.org,2002:"
# markers the resolver gives to untagged nodes; any other tag on a node was written in the file
_PLAIN = "tag:auvform,2024:plain"
_QUOTED = "tag:auvform,2024:quoted"
_SEQ = "tag:auvform,2024:seq"
_MAP = "tag:auvform,2024:map"
_EXPLICIT = "!"


_Base = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml when available: 15× faster


class _Loader(_Base):  # type: ignore[valid-type, misc]
    """Safe loader whose resolver marks untagged nodes, so explicit tags can be refused.

    PyYAML calls ``resolve`` only for nodes without a tag (or with the non-specific ``!``,
    which libyaml reports as not implicit). libyaml also caps nesting at 1,000 levels, so deep
    nesting is a parse error, not a crash.
    """

    def resolve(self, kind: Any, value: Any, implicit: Any) -> str:
        if kind is yaml.ScalarNode:
            if implicit[0]:
                return _PLAIN
            return _QUOTED if implicit[1] else _EXPLICIT
        if not implicit:
            return _EXPLICIT
        return _SEQ if kind is yaml.SequenceNode else _MAP


def _tag_text(tag: str) -> str:
    return "!!" + tag[len(_STD) :] if tag.startswith(_STD) else tag


class _Reported:
    """The stand-in for a value whose problem is already recorded (`_Doc.reported`)."""

    def __repr__(self) -> str:
        return "<reported>"


REPORTED = _Reported()


class _Skip(Exception):
    """A check met a `REPORTED` value: its problem is told already; skip the check."""


class _Doc:
    """Walks a composed node graph into plain Python values, recording positions."""

    def __init__(self, file: str) -> None:
        self.file = file
        self.lines: dict[str, int] = {}
        self.columns: dict[str, int] = {}
        self.texts: dict[str, str] = {}  # the text of each plain number, for exact decimals
        self.visited = 0
        self.errors: list[ConfigError] = []  # problems that do not stop the walk
        self.reported_keys: list[str] = []  # the keys of the values `reported` stands in for

    def error(self, node: yaml.Node, key: str, message: str) -> ConfigError:
        m = node.start_mark
        return ConfigError(self.file, m.line + 1, key, message, m.column + 1)

    def reported(self, node: yaml.Node, key: str, message: str) -> _Reported:
        """Record a bad number and stand in for it (`REPORTED`): the validator skips the checks
        that would read it, so it is reported once, beside the file's other problems."""
        self.errors.append(self.error(node, key, message))
        self.reported_keys.append(key)
        if len(self.errors) >= MAX_ERRORS:
            raise ConfigError.several(self.errors, truncated=True)
        return REPORTED

    def mark(self, key: str, node: yaml.Node) -> None:
        if key not in self.lines:
            self.lines[key] = node.start_mark.line + 1
            self.columns[key] = node.start_mark.column + 1

    def value(self, node: yaml.Node, key: str) -> Any:
        self.visited += 1
        if self.visited > MAX_NODES:
            raise self.error(
                node,
                key,
                f"document too large or alias expansion too deep (more than {MAX_NODES} nodes)",
            )
        self.mark(key, node)
        tag = node.tag or ""
        if tag not in (_PLAIN, _QUOTED, _SEQ, _MAP):
            raise self.error(
                node,
                key,
                f"explicit YAML tags are not allowed (got {_tag_text(tag)!r}): a fleet file "
                "holds plain values, lists and mappings only",
            )
        if isinstance(node, yaml.ScalarNode):
            return self.scalar(node, key)
        if isinstance(node, yaml.SequenceNode):
            return [self.value(item, f"{key}[{i}]") for i, item in enumerate(node.value)]
        if isinstance(node, yaml.MappingNode):
            out: dict[str, Any] = {}
            for knode, vnode in node.value:
                if not isinstance(knode, yaml.ScalarNode):
                    raise self.error(knode, key, "keys must be plain names, not lists or mappings")
                if knode.tag not in (_PLAIN, _QUOTED):
                    raise self.error(
                        knode,
                        key,
                        f"explicit YAML tags are not allowed (got {_tag_text(knode.tag)!r})",
                    )
                name = str(knode.value)
                child = f"{key}.{name}" if key else name
                if not name or name in out:  # recorded, and the value left out
                    self.errors.append(
                        self.error(
                            knode,
                            child,
                            f"duplicate key (first given on line {self.lines.get(child, '?')})"
                            if name
                            else "empty key",
                        )
                    )
                    if len(self.errors) >= MAX_ERRORS:
                        raise ConfigError.several(self.errors, truncated=True)
                    continue
                self.lines[child] = knode.start_mark.line + 1
                self.columns[child] = knode.start_mark.column + 1
                out[name] = self.value(vnode, child)
            return out
        raise self.error(node, key, "unsupported YAML node")  # pragma: no cover

    def scalar(self, node: yaml.ScalarNode, key: str) -> Any:
        text = node.value
        if node.tag == _QUOTED:
            return str(text)  # quoted or block: a string, never a number
        if text in _NULL:
            return None
        low = text.lower()
        if low in _BOOL:
            return _BOOL[low]
        if _INT.match(text):
            if len(text) > 30:
                return self.reported(node, key, "number too large")
            self.texts[key] = text
            return int(text)
        if _FLOAT.match(text) or _INF.match(text) or _NAN.match(text):
            if len(text) > 60:
                return self.reported(node, key, "number too long")
            if not exponent_in_range(text):
                return self.reported(node, key, f"exponent out of range (at most ±{MAX_EXPONENT})")
            problem = as_written(text) if _FLOAT.match(text) else None
            if problem:  # every number is used as written, or refused (`as_written`)
                return self.reported(node, key, problem)
            self.texts[key] = text
            if _NAN.match(text):
                return math.nan
            if _INF.match(text):
                return -math.inf if text.startswith("-") else math.inf
            return float(text)
        return str(text)


def _position(text: str, index: int) -> tuple[int, int]:
    """1-based line and column of a character offset."""
    line = text.count("\n", 0, index) + 1
    return line, index - (text.rfind("\n", 0, index) + 1) + 1


def _yaml_problem(text: str, exc: yaml.MarkedYAMLError) -> tuple[int | None, int | None, str]:
    """Translate a PyYAML/libyaml error into (line, column, message) a person can act on."""
    mark = exc.problem_mark or exc.context_mark
    problem = " ".join(str(exc.problem or exc.context or "invalid YAML").split())
    if mark is None:
        return None, None, f"invalid YAML: {problem}"
    line, col = mark.line + 1, mark.column + 1
    lines = text.splitlines()
    src = lines[mark.line] if 0 <= mark.line < len(lines) else ""
    ctx = exc.context_mark
    at = f"line {ctx.line + 1}, column {ctx.column + 1}" if ctx is not None else "above"
    # a tab in the indentation (or anywhere YAML cannot take it)
    if "tab" in problem or (0 <= mark.column < len(src) and src[mark.column] == "\t"):
        lead = len(src) - len(src.lstrip(" \t"))
        tab = src.find("\t", 0, lead) if "\t" in src[:lead] else mark.column
        return line, tab + 1, "tabs are not allowed for indentation; use spaces"
    if "\t" in src[: len(src) - len(src.lstrip(" \t"))]:
        return line, src.index("\t") + 1, "tabs are not allowed for indentation; use spaces"
    if problem.startswith("mapping values are not allowed"):
        return (
            line,
            col,
            (
                "invalid YAML: unexpected ':' (check this line's indentation against the line "
                "above, or quote a value that contains ': ')"
            ),
        )
    if problem.startswith("did not find expected key") or problem.startswith(
        "did not find expected '-' indicator"
    ):
        return (
            line,
            col,
            (
                "invalid YAML: bad indentation (this line is not aligned with the keys or "
                f"list items of the block that starts at {at})"
            ),
        )
    if problem.startswith("could not find expected ':'") and ctx is not None:
        return (
            ctx.line + 1,
            ctx.column + 1,
            ("invalid YAML: a key without ':' (or a line indented as if it continued a value)"),
        )
    if problem.startswith("did not find expected ',' or"):
        closer = "]" if "]" in problem else "}"
        return (
            line,
            col,
            f"invalid YAML: missing ',' or unclosed '{'[' if closer == ']' else '{'}' opened at {at}",
        )
    if "found unexpected end of stream" in problem and exc.context and "quoted" in exc.context:
        return line, col, f"invalid YAML: unclosed quote opened at {at}"
    if "cannot start any token" in problem and 0 <= mark.column < len(src):
        ch = src[mark.column]
        if ch in "@`":
            return line, col, f"invalid YAML: {ch!r} is reserved and cannot start a value; quote it"
        return line, col, f"invalid YAML: character {ch!r} cannot start a value; quote it"
    if problem.startswith("found undefined alias"):
        return line, col, "invalid YAML: alias (*name) used before any anchor (&name) defines it"
    return line, col, f"invalid YAML: {problem}"


def _compose(text: str, file: str) -> yaml.Node | None:
    # a cheap bound on the number of nodes before parsing anything: every scalar but the first
    # of a line is preceded by a separator
    if text.count(",") + text.count("\n") > 2 * MAX_NODES:
        raise ConfigError(file, None, "", f"too many values for a fleet file (over {MAX_NODES})")
    try:
        return yaml.compose(text, Loader=_Loader)
    except yaml.MarkedYAMLError as exc:
        line, col, message = _yaml_problem(text, exc)
        raise ConfigError(file, line, "", message, col) from None
    except yaml.reader.ReaderError as exc:
        # a character YAML does not take anywhere (a control character). libyaml gives a byte
        # offset; the first occurrence of the character is the one it stopped at
        ch = exc.character if isinstance(exc.character, str) else chr(int(exc.character))
        at = text.find(ch)
        line, col = _position(text, at if at >= 0 else min(int(exc.position), len(text)))
        raise ConfigError(
            file,
            line,
            "",
            f"character {ch!r} is not allowed in YAML (write it as an escape in a double-quoted "
            "string)",
            col,
        ) from None
    except yaml.YAMLError as exc:
        problem = " ".join(str(getattr(exc, "problem", None) or exc).split())
        raise ConfigError(file, None, "", f"invalid YAML: {problem}") from None
    except RecursionError:
        raise ConfigError(file, None, "", "invalid YAML: nesting too deep") from None
