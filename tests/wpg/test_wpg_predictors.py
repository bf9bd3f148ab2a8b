"""Wrench prediction over the horizon: the paper's constant hold and linear extrapolation."""

import numpy as np
import pytest

from cocarry.errors import UnknownNameError
from cocarry.wpg.predictors import ConstantPredictor, LinearPredictor, make_predictor
from cocarry.wpg.profiles import load_profile
from cocarry.wpg.standalone import prediction_error_rms


def test_constant_holds_the_last_measurement() -> None:
    p = ConstantPredictor()
    p.update(0.0, np.arange(6.0))
    np.testing.assert_array_equal(p.predict(np.array([0.1, 1.0])), np.tile(np.arange(6.0), (2, 1)))


def test_linear_follows_a_ramp_then_fades_its_slope() -> None:
    p = LinearPredictor(window_s=0.3, fade_s=1.0)
    for k in range(100):
        t = 0.005 * k
        p.update(t, np.array([10.0 * t, 0, 0, 0, 0, 0]))
    t_now = 0.495
    got = p.predict(np.array([t_now, t_now + 0.1, t_now + 5.0]))[:, 0]
    assert got[0] == pytest.approx(10 * t_now, abs=1e-9)
    assert got[1] == pytest.approx(10 * t_now + 10 * (1 - np.exp(-0.1)), abs=1e-9)
    assert got[2] < 10 * t_now + 10.0  # the extrapolation is bounded by slope x fade time


def test_unknown_predictor_lists_the_valid_ones() -> None:
    with pytest.raises(UnknownNameError, match="linear"):
        make_predictor("kalman")


def test_linear_predicts_a_ramping_force_better_than_constant() -> None:
    ramp = load_profile("ramp_150")
    constant = prediction_error_rms(ramp, "constant", 16.0, noise_n=1.0)
    linear = prediction_error_rms(ramp, "linear", 16.0, noise_n=1.0)
    assert linear < 0.6 * constant
    # on a force that switches on and off, holding is about as good
    steps = load_profile("pull_stop_pull")
    assert prediction_error_rms(steps, "linear", 16.0) < 1.2 * prediction_error_rms(
        steps, "constant", 16.0
    )
