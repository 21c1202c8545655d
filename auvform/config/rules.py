"""The value rules of the fleet file and of the options that stand in for its values.

Each rule returns ``(value, None)`` or ``(None, message)``; the file's validator
(`auvform.config.loader`) and the option checks wrap the message in a `ConfigError` at a line or
an `OptionError` naming the option, so a value is judged by the same code wherever it comes
from. Part of `auvform.config`, which re-exports the public names.
"""

from __future__ import annotations

import difflib
import math
import numbers
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from auvform.config.errors import OptionError
from auvform.config.model import Delay
from auvform.config.yamldoc import _FLOAT
from auvform.limits import MAX_DELAY, MAX_GAIN, MAX_NAME, MAX_PERIOD
from auvform.report.escape import is_clean

# --------------------------------------------------------------------------- rules
#
# Each rule returns (value, None) or (None, message); the file's validator and the option
# checks wrap the message in a ConfigError at a line or an OptionError naming the option, so a
# value is judged by the same code wherever it comes from.


def _did_you_mean(value: Any, known: Sequence[str]) -> str:
    """'; did you mean 'x'?' for the closest known name, or the list of known names."""
    close = difflib.get_close_matches(value, known, n=1) if isinstance(value, str) else []
    if close:
        return f"; did you mean '{close[0]}'?"
    return f" (known: {', '.join(known)})"


def _kind(value: Any) -> str:
    if value is None:
        return "nothing"
    if isinstance(value, bool):
        return f"a boolean ({str(value).lower()})"
    if isinstance(value, (int, float)):
        return f"a number ({value:g})" if abs(value) < 1e30 else "a number"
    if isinstance(value, str):
        return f"a string ({value[:30]!r})"
    if isinstance(value, (list, tuple)):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    return type(value).__name__


def _rule_integer(
    value: Any, lo: int | None = None, hi: int | None = None
) -> tuple[Any, str | None]:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        return None, f"expected an integer, got {_kind(value)}"
    if isinstance(value, numbers.Integral):
        value = int(value)
    else:
        x = float(value)
        if not (math.isfinite(x) and x.is_integer()):
            return None, f"expected an integer, got {value!r}"
        value = int(x)
    if lo is not None and value < lo:
        return None, f"must be at least {lo}, got {value}"
    if hi is not None and value > hi:
        return None, f"must be at most {hi}, got {value}"
    return value, None


def _rule_number(
    value: Any, positive: bool = False, hi: float = math.inf, lo: float = -math.inf
) -> tuple[Any, str | None]:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        return None, f"expected a number, got {_kind(value)}"
    try:
        x = float(value)
    except OverflowError:
        return None, "number too large"
    if not math.isfinite(x):
        return None, f"must be finite, got {x}"
    if positive and x <= 0:
        return None, f"must be positive, got {x:.12g}"
    if x > hi:
        return None, f"must be at most {hi:g}, got {x:.12g}"
    if x < lo:
        return None, f"must be at least {lo:g}, got {x:.12g}"
    return x, None


def _quoted(result: tuple[Any, str | None], value: Any) -> tuple[Any, str | None]:
    """A rule's result, with a hint when the file quoted a number (``alpha: "0.25"`` is text)."""
    got, problem = result
    if problem and isinstance(value, str) and _FLOAT.match(value.strip()):
        problem += ": a quoted number is text in YAML; remove the quotes"
    return got, problem


def _rule_name(value: Any) -> tuple[Any, str | None]:
    if not isinstance(value, str) or not value:
        return None, f"expected a non-empty string, got {_kind(value)}"
    if len(value) > MAX_NAME:
        return None, f"names are at most {MAX_NAME} characters, got {len(value)}"
    if not is_clean(value) or value != value.strip():
        return None, (
            f"names must be printable text without control characters or surrounding "
            f"spaces, got {value!r}"
        )
    return value, None


_GAIN_CAPS = {"alpha": MAX_GAIN, "beta": MAX_GAIN, "T": MAX_PERIOD}


def _option_rule(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """Call a rule of `auvform.options` (the one source of the option rules) and give its
    error as this module's `OptionError` (a `ConfigError`), same flag, same words."""
    from auvform import options

    try:
        return fn(*args, **kwargs)
    except options.OptionError as exc:
        raise OptionError(exc.flag, exc.message) from None


def validate_gain_option(option: str, value: Any) -> float:
    """Check a gain or period given as ``option`` (``--alpha``, ``--beta``, ``--T``).

    The rule is `auvform.options.parse_gain` (the CLI's, the file's bounds): a finite number
    in (0, MAX_GAIN] (α, β) or (0, MAX_PERIOD] (T). Returns it as a float.

    Raises
    ------
    OptionError
        Naming ``option``; also for a value that is not a number (a text, a boolean).
    """
    from auvform.options import parse_gain

    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise OptionError(option, f"expected a number, got {_kind(value)}")
    x = _option_rule(parse_gain, float(value), option)
    return float(x)


def validate_delay_option(option: str, text: str, varying: bool | None = None) -> Delay | None:
    """Parse a delay bound given as ``MIN:MAX`` (or ``D``, or ``none``) by ``option``.

    The rule is `auvform.options.parse_delay_range`, the file's ``delay`` section's (0 ≤ MIN ≤
    MAX ≤ MAX_DELAY). Whether it fits a fleet (the lifted dimension, `MAX_LIFTED`) is checked by
    `FleetConfig.with_delay`.
    """
    from auvform.options import parse_delay_range

    got = _option_rule(parse_delay_range, text, MAX_DELAY, option)
    if got is None:
        return None
    return Delay(got[0], got[1], True if varying is None else bool(varying))
