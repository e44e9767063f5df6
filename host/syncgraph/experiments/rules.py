"""The rules shared by several experiments, each with its reason and source.

Where the paper states a value it is used; where it leaves one open, the rule here is either a
physical argument or a neutral default, fixed before any run. Experiments build their
``PROTOCOL`` from these so one rule has one wording everywhere.
"""

from __future__ import annotations

from .protocol import Choice

K_INTRA = 200.0
"""The intra-subgraph coupling of every experiment after Fig. 2A (see ``K_RULE``)."""
K_RULE = Choice(K_INTRA, "the top of the paper's Fig. 2A sweep (k = 0..200), where the paper's all-to-all networks "
                         "of every size were synchronised; the paper asks for a 'sufficiently large' k after that",
                "paper")
G_RULE = Choice(K_INTRA, "inter-subgraph strength equal to the intra strength k (neutral: neither group of links "
                         "dominates); the paper gives no value", "default")
"""One inter-link strength g for Fig. 2B, 3, 5 and 6: the paper says the learned links have 'a fixed strength |g|'
'as earlier', and that leader-follower 'coupling strength was kept the same for each connection'."""

WEIGHTING_RULE = Choice("k/N", "eq. 2 normalises by N, the only normalisation the paper writes; k/d (every node the "
                               "same total coupling whatever d) is reported beside it", "paper")
WEIGHTINGS = ("k/N", "k/d")

FREQUENCIES_RULE = Choice("assigned", "paper, Results: natural frequencies drawn from a Gaussian (0.2 Hz standard "
                                      "deviation) and PWM values calibrated so each leg runs near its frequency; "
                                      "'plant' (every base at the mean's comparator) is the named variant",
                          "paper")
FREQUENCY_VARIANTS = ("assigned", "plant")
MEAN_HZ_RULE = Choice(2.0, "the paper omits the mean; its Fig. 4 band-pass (1.7-3.5 Hz) keeps the legs' rotation, "
                           "and 2 Hz, inside it, is the emulated leg's mid-range comparator", "paper")
STD_HZ_RULE = Choice(0.2, "paper, Results: standard deviation 0.2 Hz", "paper")
CALIBRATION_RULE = Choice("per-leg", "paper: each leg's PWM calibrated to its own frequency; two uncoupled 4 s windows "
                                     "at comparators 800 and 1200 on the trial's own legs give each leg's line", "paper")
ROLLING_RULE = Choice(10, "paper, Materials and Methods: rolling average over 10 samples", "paper")

PLANTS = ("realistic", "ideal")
"""The realistic DC-motor plant (its dead zone and spread were fitted to Fig. 2A) and the ideal linear leg."""

FITTED = {
    "plant dead zone (duty 0.25)": "fitted to Fig. 2A: set so the critical couplings fall in the paper's k = 0..200 "
                                   "(it sets the comparator->frequency slope, i.e. how much frequency a unit of "
                                   "coupling buys)",
    "plant per-leg spread (2.0 +- 0.2 Hz at cmp 1000)": "fitted to the paper's 0.2 Hz; with the paper's calibrated "
                                                        "frequencies (the default) each leg is calibrated to its drawn "
                                                        "frequency, so this spread only acts in the 'plant' variant",
}
"""What was fitted to which figure; every other comparison in the report is a prediction."""


def trial_count_reason(count: int, what: str) -> str:
    """The reason text of a trial count taken from the paper."""
    return f"paper: {what} ({count})"
