"""The descent gate on the hook's predicted error: a steady turn is served, a swerve is not, and
every refusal says why."""

from __future__ import annotations

import math

import pytest

from bridge.guidance.hook_error import HookErrorConfig, HookErrorGate

FRAME_S = 0.05


def _feed(gate: HookErrorGate, rates: list[float], speed: float = 2.0) -> list[tuple[float, float]]:
    """Frames at 20 Hz with these turn rates; returns small residuals (RTK) at their times."""
    residuals = []
    for k, rate in enumerate(rates):
        gate.observe(k * FRAME_S, rate, speed)
        residuals.append((k * FRAME_S, 0.005))
    return residuals


def test_a_steady_turn_of_12_deg_s_at_2_m_s_is_served() -> None:
    gate = HookErrorGate()
    v = gate.verdict(_feed(gate, [12.0] * 40))
    assert v.allowed, v.reason
    assert v.swerve_m == pytest.approx(0.0)
    assert 0.0 < v.turn_m < HookErrorConfig().budget_m


def test_a_sudden_swerve_is_refused_with_its_share() -> None:
    gate = HookErrorGate()
    v = gate.verdict(_feed(gate, [0.0] * 30 + [12.0] * 5))  # 0 to 12 deg/s within 0.25 s
    assert not v.allowed
    assert v.reason.startswith("predicted hook error")
    assert "swerve" in v.reason and v.swerve_m > v.turn_m


def test_a_swerve_is_served_again_once_the_window_has_passed() -> None:
    gate = HookErrorGate()
    residuals = _feed(gate, [0.0] * 30 + [12.0] * 30)  # 1.5 s on the new turn
    assert gate.verdict(residuals).allowed


def test_a_figure_eights_reversal_is_refused() -> None:
    gate = HookErrorGate()
    v = gate.verdict(_feed(gate, [11.5] * 30 + [-11.5] * 5))
    assert not v.allowed and "swerve" in v.reason


def test_poor_prediction_is_refused_by_its_residuals() -> None:
    gate = HookErrorGate()
    _feed(gate, [0.0] * 30)
    v = gate.verdict([(k * FRAME_S, 0.12) for k in range(30)])  # 12 cm off the track each frame
    assert not v.allowed
    assert "residual rms 12.0 cm" in v.reason
    assert v.prediction_m == pytest.approx(0.12)


def test_old_residuals_do_not_count() -> None:
    gate = HookErrorGate()
    _feed(gate, [0.0] * 60)
    old = [(k * FRAME_S, 0.5) for k in range(20)]  # 2 s before the latest frame
    assert gate.verdict(old).allowed


def test_turning_harder_than_the_limit_is_refused() -> None:
    gate = HookErrorGate()
    v = gate.verdict(_feed(gate, [-20.0] * 40, speed=0.5))
    assert v.reason == "platform turning -20.0 deg/s (a descent needs 15 or less)"


def test_nothing_known_is_refused() -> None:
    assert HookErrorGate().verdict([]).reason == "no platform motion known yet"


def test_the_same_fix_observed_twice_counts_once() -> None:
    gate = HookErrorGate()
    _feed(gate, [12.0] * 20)
    gate.observe(0.0, -12.0, 2.0)  # an old fix again: ignored
    assert gate.verdict([]).allowed


def test_turn_part_is_the_points_acceleration_times_the_lag() -> None:
    cfg = HookErrorConfig(lag_s2=0.5, budget_m=1.0)
    gate = HookErrorGate(cfg)
    v = gate.verdict(_feed(gate, [10.0] * 30, speed=3.0))
    assert v.turn_m == pytest.approx(0.5 * math.radians(10.0) * 3.0)


@pytest.mark.parametrize("bad", [-1.0, math.nan, math.inf])
def test_config_refuses_bad_values(bad: float) -> None:
    with pytest.raises(ValueError, match="budget_m"):
        HookErrorConfig(budget_m=bad)
