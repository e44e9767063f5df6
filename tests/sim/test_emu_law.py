"""The integer law in the emulator: the collective synchronises with it as with the float law, and
run side by side on the paper's network the two never differ by more than one comparator count."""

from __future__ import annotations

import numpy as np
import pytest

import syncgraph
from syncgraph.topology.build import build_family

PAPER = dict(modules=9, k=300, g=450, total=6)


def _run(url: str, positive: int, seconds: float = 20.0):  # noqa: ANN202
    with syncgraph.connect(url) as dev:
        dev.push(build_family("phase", positive=positive, **PAPER))
        dev.start()
        rec = dev.run_for(seconds)
        return rec, dev.stats()


@pytest.mark.parametrize("positive", [0, 6])
def test_side_by_side_the_laws_differ_by_at_most_one_count(positive: int) -> None:
    rec, stats = _run("emu://?modules=9&seed=3&law-compare", positive)
    assert stats["law_compare_ticks"] >= len(rec.tick) - 2  # every driving tick was computed both ways
    assert stats["law_compare_max_diff"] <= 1
    # Differences exist (rounding boundaries), so the comparison is really looking.
    assert stats["law_compare_differing"] > 0


def test_the_integer_law_synchronises_like_the_float_law() -> None:
    fixed, fstats = _run("emu://?modules=9&seed=4&law=fixed&law-compare", positive=6)
    flt, _ = _run("emu://?modules=9&seed=4", positive=6)
    assert fstats["law_compare_max_diff"] <= 1
    last = slice(-40, None)  # the last 3 s
    for r_fixed, r_float in ((fixed.r_left, flt.r_left), (fixed.r_right, flt.r_right)):
        assert np.mean(r_fixed[last]) > 0.9
        assert abs(np.mean(r_fixed[last]) - np.mean(r_float[last])) < 0.05
    # positive inter links: the two subgraphs in phase under either law
    assert abs(np.mean(fixed.phase_difference()[last])) < 0.5


def test_a_bad_law_name_is_refused_by_name() -> None:
    with pytest.raises(Exception, match="--law: bad value 'double', expected float or fixed"):
        syncgraph.connect("emu://?modules=2&law=double")
