"""The text of one simulation (report/_run_text.py) on hand-built results."""

from __future__ import annotations

from ppc_verify.report import render_simulation
from ppc_verify.simulation import IntegratorStats, SimulationResult


def _result(t_final: float) -> SimulationResult:
    return SimulationResult(
        status="ok", message="every active edge stayed inside both funnels on [0, 5]", horizon=5.0,
        t_final=t_final, jacobian="paper", max_abs_yhat=0.7602961234, max_abs_zhat=0.5,
        spread_x=(0.25, 0.125), spread_v=(1.5, 0.0), initial_spread_x=(3.0, 2.0), initial_spread_v=(4.5, 1.0),
        stats=IntegratorStats("LSODA", nfev=1544, steps=733, segments=20, wall_time=0.01234),
    )


def test_the_text_of_a_run_line_by_line() -> None:
    """Each line written out by hand from the fields (6 significant digits for maxima, 3 for spreads)."""
    assert render_simulation(_result(5.0)).splitlines() == [
        "simulation: ok (paper J, horizon 5 s)",
        "  every active edge stayed inside both funnels on [0, 5]",
        "  max |ŷ| = 0.760296, max |ẑ| = 0.5",
        "  spread x: 3 → 0.25, 2 → 0.125",
        "  spread v: 4.5 → 1.5, 1 → 0",
        "  integrator: LSODA, 733 steps, 1544 evaluations, 20 segments, 0.0123 s",
    ]


def test_a_run_that_did_not_start_shows_no_maxima_and_only_the_initial_spread() -> None:
    text = render_simulation(_result(0.0)).splitlines()
    assert text[2] == "  max |ŷ|, max |ẑ|: none (the run did not start)"
    assert text[3] == "  spread x: 3, 2 (at t = 0; the run did not start)"
    assert text[4] == "  spread v: 4.5, 1 (at t = 0; the run did not start)"


def test_summary_is_the_rendered_text() -> None:
    result = _result(5.0)
    assert result.summary() == render_simulation(result)
