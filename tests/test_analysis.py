"""thickening_onset on curves whose onset is known."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from susp_cli.analysis import thickening_onset


@settings(max_examples=60, deadline=None)
@given(lo=st.floats(1.0, 100.0), ratio=st.floats(1.5, 100.0), log_onset=st.floats(-0.8, 1.8))
def test_sigmoid_onset_recovered(lo, ratio, log_onset):
    """A sigmoid in log stress, symmetric about its onset: the log-midpoint is the onset,
    found to within the interpolation error of a fine grid."""
    stress = np.logspace(-2, 3, 51)
    x = np.log10(stress) - log_onset
    eta = lo * ratio ** (1.0 / (1.0 + np.exp(-4.0 * x)))
    # the curve's own end values are not quite the plateaus: the midpoint of the ends shifts
    # the crossing a little; compare with the exact crossing of that midpoint
    mid = 0.5 * (np.log10(eta[0]) + np.log10(eta[-1]))
    frac = (mid - math.log10(lo)) / math.log10(ratio)
    exact = log_onset + math.log(frac / (1.0 - frac)) / 4.0
    assert math.log10(thickening_onset(stress, eta)) == pytest.approx(exact, abs=0.02)


def test_onset_unordered_input_and_refusals():
    s = np.array([100.0, 0.1, 10.0, 1.0])
    eta = np.array([100.0, 10.0, 90.0, 20.0])
    # midpoint log10 eta = 1.5: between stress 1 (log eta 1.30) and 10 (1.95)
    expected = 10 ** (0 + (1.5 - math.log10(20.0)) / (math.log10(90.0) - math.log10(20.0)))
    assert thickening_onset(s, eta) == pytest.approx(expected)
    assert math.isnan(thickening_onset(s, [10.0, 100.0, 90.0, 20.0][::-1]))  # thins: no onset
    assert math.isnan(thickening_onset(s, [np.inf, 10.0, 90.0, 20.0]))  # jammed at the top
    assert math.isnan(thickening_onset(s[:2], eta[:2]))
