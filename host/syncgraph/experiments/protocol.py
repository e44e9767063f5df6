"""Every open parameter of an experiment, fixed by a written rule before the run.

Each experiment module declares ``PROTOCOL``: parameter name -> :class:`Choice` (its value, the
rule's reason, and where the rule comes from: a sentence of the paper, a physical argument, or a
neutral default). The values are decided here, never by which one reproduces a figure; a user
changes one with ``--set NAME=VALUE`` and scans one with ``--vary NAME=v1,v2,...``, and
results.json records every value beside its reason under ``"protocol"``.

``--quick`` may only change the number of trials and of sweep points (``QUICK_MAY_CHANGE``);
windows, settle times and thresholds are protocol and stay.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal, Mapping, Sequence

Source = Literal["paper", "physics", "default"]
SOURCES: tuple[str, ...] = ("paper", "physics", "default")


@dataclass(frozen=True)
class Choice:
    """One open parameter: its value and the written rule that gave it."""

    value: Any
    reason: str
    source: Source

    def __post_init__(self) -> None:
        if self.source not in SOURCES:
            raise ValueError(f"source must be one of {SOURCES}, got {self.source!r}")
        if not self.reason.strip():
            raise ValueError("a protocol choice needs its reason")


def coerce(name: str, raw: Any, like: Any) -> Any:
    """``raw`` (often text from the command line) as the type of the default ``like``.

    Raises:
        ValueError: the text is not a value of that type (the message names the parameter).
    """
    if not isinstance(raw, str):
        return raw
    text = raw.strip()
    try:
        if isinstance(like, bool):
            low = text.lower()
            if low in ("1", "true", "yes", "on"):
                return True
            if low in ("0", "false", "no", "off"):
                return False
            raise ValueError(text)
        if isinstance(like, int):
            return int(text)
        if isinstance(like, float):
            return float(text)
        if isinstance(like, (tuple, list)):
            return tuple(coerce(name, p, like[0] if like else text) for p in text.split("+") if p)
    except ValueError:
        raise ValueError(f"{name}: {raw!r} is not a {type(like).__name__}") from None
    return text


def resolve(defaults: Mapping[str, Choice], overrides: Mapping[str, Any] | None = None,
            allowed: Mapping[str, Sequence[Any]] | None = None) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    """The values to run with and the ``"protocol"`` object of results.json.

    An overridden parameter keeps its source and says in its reason that it was set by hand and
    what the rule would have given. ``allowed`` lists the only values some parameters may take.

    Raises:
        ValueError: an unknown parameter (the message lists the known ones) or a bad value.
    """
    overrides = dict(overrides or {})
    unknown = sorted(set(overrides) - set(defaults))
    if unknown:
        raise ValueError(f"unknown parameter(s) {', '.join(unknown)}; this experiment's are: {', '.join(defaults)}")
    values: dict[str, Any] = {}
    table: dict[str, dict[str, Any]] = {}
    for name, choice in defaults.items():
        if name in overrides:
            v = coerce(name, overrides[name], choice.value)
            if allowed and name in allowed and v not in allowed[name]:
                raise ValueError(f"{name}: {v!r} is not one of {', '.join(map(str, allowed[name]))}")
            reason = f"set by hand (the rule gives {choice.value!r}: {choice.reason})" if v != choice.value \
                else choice.reason
        else:
            v, reason = choice.value, choice.reason
        values[name] = v
        table[name] = {"value": list(v) if isinstance(v, tuple) else v, "reason": reason, "source": choice.source}
    return values, table


def parse_assignment(text: str) -> tuple[str, str]:
    """``NAME=VALUE`` -> (name, raw value).

    Raises:
        ValueError: no ``=`` or an empty name or value.
    """
    name, sep, value = text.partition("=")
    if not sep or not name.strip() or not value.strip():
        raise ValueError(f"expected NAME=VALUE, got {text!r}")
    return name.strip(), value.strip()


def parse_vary(text: str) -> tuple[str, list[str]]:
    """``NAME=v1,v2,...`` -> (name, raw values); at least two values.

    Raises:
        ValueError: not of that form, or fewer than two values.
    """
    name, value = parse_assignment(text)
    vals = [v.strip() for v in value.split(",") if v.strip()]
    if len(vals) < 2:
        raise ValueError(f"--vary {name} needs at least two values separated by commas, got {value!r}")
    return name, vals


@dataclass(frozen=True)
class Trials:
    """How many independent trials an experiment runs and where that count comes from."""

    full: int
    quick: int
    reason: str

    def count(self, quick: bool, given: int | None = None) -> int:
        if given is not None:
            if given < 1:
                raise ValueError(f"trials must be at least 1, got {given}")
            return given
        return self.quick if quick else self.full


QUICK_MAY_CHANGE = ("trials", "points")
"""What ``--quick`` may reduce; everything in an experiment's PROTOCOL is the same in both."""
