"""Sensitivity: an experiment's headline over a range of one parameter, the others at their rules.

A parameter is either one of the experiment's ``PROTOCOL`` entries or a *device* parameter that
changes the emulator (``DEVICE_PARAMETERS``). ``SCANS`` are the ones ``reproduce`` runs: those
that can change one of the paper's conclusions. Each scan gives one entry of results.json
``"sensitivity"``: the values, the experiment's headline metric at each, and whether the paper's
conclusion holds there (the experiment's own ``holds`` test).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from .common import with_query


def dead_zone_url(url: str, dead_zone_duty: float) -> str:
    """The linear leg with the comparator->frequency slope a dead zone of ``dead_zone_duty`` gives.

    The realistic motor's dead zone matters to coupling through its slope: with 2 Hz at cmp 1000
    and no motion below duty dz, d(freq)/d(cmp) = 2 / (1000 - 2000 dz) Hz per count; the linear
    leg reaching F rev/s at TOP has F / 2000. So F = 4 / (1 - 2 dz) (dz = 0: the plain linear leg,
    dz = 0.25: the realistic plant's slope). The legs' own spread is absent; the assigned
    frequencies give the spread.
    """
    dz = float(dead_zone_duty)
    if not 0.0 <= dz < 0.45:
        raise ValueError(f"dead_zone_duty must be in [0, 0.45), got {dz}")
    return with_query(url, plant="ideal", ideal_hz=f"{4.0 / (1.0 - 2.0 * dz):.6g}", encoder="abs12")


def spread_url(url: str, spread_scale: float) -> str:
    """The realistic plant with its per-leg spread scaled (1 = the spread fitted to Fig. 2A)."""
    if float(spread_scale) < 0:
        raise ValueError(f"spread_scale must be >= 0, got {spread_scale}")
    return with_query(url, spread_scale=f"{float(spread_scale):g}")


DEVICE_PARAMETERS: dict[str, tuple[Callable[[str, Any], str], Any, str]] = {
    "dead_zone_duty": (dead_zone_url, 0.25, "the realistic plant's dead zone (fitted to Fig. 2A), scanned as "
                                            "the slope it gives on the linear leg"),
    "spread_scale": (spread_url, 1.0, "the realistic plant's per-leg spread (fitted to Fig. 2A), scaled"),
}
"""Parameters of the emulated plant: name -> (URL for a value, the fitted value, what it is)."""


@dataclass(frozen=True)
class Scan:
    """One sensitivity scan that reproduce runs."""

    experiment: str
    parameter: str
    values: tuple[Any, ...]
    trials: int | None = None
    """Independent trials per value (None: the experiment's own count)."""
    note: str = ""


SCANS: tuple[Scan, ...] = (
    Scan("lf-compare", "cbe_weight", (20.0, 40.0, 60.0, 80.0)),
    Scan("lf-compare", "lf_g", (100.0, 200.0, 400.0)),
    Scan("lf-compare", "learner_during_deactivation", ("frozen", "relearning")),
    Scan("faults", "k", (100.0, 200.0, 300.0, 400.0), note="k/N weighting only"),
    Scan("phase", "g", (100.0, 200.0, 300.0, 450.0)),
    Scan("sweep", "dead_zone_duty", (0.0, 0.1, 0.2, 0.25, 0.3), trials=5,
         note="5 trials per N and value, on the linear leg with the slope each dead zone gives"),
)
"""The parameters the paper leaves open that can change a headline conclusion."""

SCAN_FIXED = {("faults", "k"): {"weightings": ("k/N",)}}
"""Other settings a scan runs with (the faults k scan scores the headline weighting only; the k/d
weighting is already run beside it in the main run)."""


def quick_values(values: Sequence[Any]) -> tuple[Any, ...]:
    """--quick scans the ends of each range only (fewer points, same protocol)."""
    return (values[0], values[-1]) if len(values) > 2 else tuple(values)


def split(parameter: str, value: Any, url: str) -> tuple[str, dict[str, Any]]:
    """(device URL, protocol overrides) for one value of ``parameter``."""
    if parameter in DEVICE_PARAMETERS:
        if not url.startswith("emu:"):
            raise ValueError(f"{parameter} is a parameter of the emulated plant; {url} is not an emulator")
        return DEVICE_PARAMETERS[parameter][0](url, value), {}
    return url, {parameter: value}


def entry(module: Any, parameter: str, values: Sequence[Any], runs: Sequence[Mapping[str, Any]],
          note: str = "") -> dict[str, Any]:
    """The results.json ``sensitivity`` entry of one scan from its runs (one per value)."""
    metric = module.headline(runs[0])[0] if runs else ""
    default = _default(module, parameter)
    holds = [bool(module.holds(r)) for r in runs]
    return {"parameter": parameter, "values": list(values), "metric": metric,
            "results": [module.headline(r)[1] for r in runs], "conclusion_holds": holds,
            "trials": [r["trials"] for r in runs], "default": default, "note": note,
            "summary": describe(parameter, values, holds, default,
                                "the fitted value" if parameter in DEVICE_PARAMETERS else "the rule's value")}


def _default(module: Any, parameter: str) -> Any:
    if parameter in DEVICE_PARAMETERS:
        return DEVICE_PARAMETERS[parameter][1]
    v = module.PROTOCOL[parameter].value
    return list(v) if isinstance(v, tuple) else v


def describe(parameter: str, values: Sequence[Any], holds: Sequence[bool], default: Any,
             label: str = "the rule's value") -> str:
    """Where the paper's conclusion holds and where it flips, in words (``label`` names the default)."""
    yes = [v for v, h in zip(values, holds) if h]
    no = [v for v, h in zip(values, holds) if not h]
    at = label
    d_holds = dict(zip(map(str, values), holds)).get(str(default))
    if not no:
        return f"holds at every {parameter} tried ({_list(values)})"
    if not yes:
        return f"does not hold at any {parameter} tried ({_list(values)})"
    lead = "" if d_holds is None else (f"holds at {at} {default}; " if d_holds else f"fails at {at} {default}; ")
    return f"{lead}holds for {parameter} = {_list(yes)}, flips for {_list(no)}"


def _list(vals: Sequence[Any]) -> str:
    return ", ".join(str(v) for v in vals)


def run_vary(module: Any, parameter: str, values: Sequence[Any], url: str, out: Path, trials: int | None,
             seed: int, quick: bool, params: Mapping[str, Any] | None = None,
             runner: Callable[..., dict[str, Any]] | None = None) -> dict[str, Any]:
    """Run ``module`` once per value into ``out/PARAM=VALUE`` and return the sensitivity entry."""
    runs = []
    for v in values:
        u, over = split(parameter, v, url)
        folder = out / f"{parameter}={v}"
        go = runner or module.run
        runs.append(go(u, folder, trials, seed, quick, params={**(params or {}), **over}, quiet=True, plots=False))
    return entry(module, parameter, values, runs)
