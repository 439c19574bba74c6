"""`warp-pd study` on the bar: two rungs of resolution, each measured against the closed forms.

Reference equations: bar speed c = sqrt(E/rho); static stiffness k = E A / L; behind the front
of a suddenly applied end velocity v the particles move at v.

Tolerances come from the bar's resolution study (docs/accuracy.md): the bond-based bar is
softer than the continuum by a surface layer about a horizon thick, so its errors fall about
linearly with dx: wave speed 17.0% low at dx = 25 mm (4 x 4 section), 8.7% at 12.5 mm, and
static stiffness 27.7% and 15.0% low.
"""

import pytest

from warp_pd.study import run_study


@pytest.fixture(scope="module")
def bar_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    rows, paths = run_study("bar", ["body.spacing_m=0.025,0.0125", "time.dt_fraction=0.5"], out, [], "cpu",
                            say=lambda s: None)
    return out, rows, paths


def test_study_writes_its_table_and_pareto_plot(bar_study):
    out, rows, paths = bar_study
    assert [p.name for p in paths] == ["study.csv", "study.md", "pareto.png"]
    assert all(p.stat().st_size > 200 for p in paths)
    assert len((out / "study.csv").read_text().splitlines()) == 3
    assert [r["particles"] for r in rows] == [640, 5120]


def test_bar_wave_speed_and_stiffness_against_closed_forms(bar_study):
    _, (coarse, fine), _ = bar_study
    assert coarse["wave_speed_m_s_reference"] == pytest.approx((0.89e9 / 920.0) ** 0.5)
    # the measured front moves material at the applied velocity (1% of v: the fit's noise)
    for r in (coarse, fine):
        assert r["probe_velocity_m_s"] == pytest.approx(0.1, rel=0.02)
    # softer than the continuum, by 8.7% (wave speed) and 15% (stiffness) at 12.5 mm; +-3 points
    assert fine["wave_speed_m_s"] < fine["wave_speed_m_s_reference"]
    assert fine["wave_speed_m_s_error"] == pytest.approx(0.087, abs=0.03)
    assert fine["stiffness_N_per_m_error"] == pytest.approx(0.150, abs=0.03)
    # first order in dx: halving dx about halves both errors
    for name in ("wave_speed_m_s", "stiffness_N_per_m"):
        ratio = fine[f"{name}_error"] / coarse[f"{name}_error"]
        assert 0.4 < ratio < 0.65, name


def test_surface_correction_as_a_rung(tmp_path):
    # The surface correction as a study rung (the coarse bar, 4 x 4 section): the uncorrected
    # bar's wave speed is 17% low (a surface layer a horizon thick misses bonds); the energy
    # method gives each surface point the bulk's axis energies, leaving 4% (docs/accuracy.md);
    # asserted as at most half the uncorrected error, and a faster front than without.
    rows, _ = run_study("bar", ['body.surface_correction="none","energy"', "body.spacing_m=0.025",
                                "time.dt_fraction=0.5"], tmp_path, [], "cpu", say=lambda s: None)
    none, energy = rows
    assert energy["wave_speed_m_s"] > none["wave_speed_m_s"]
    assert energy["wave_speed_m_s_error"] < 0.5 * none["wave_speed_m_s_error"]


def test_pareto_front_keeps_the_points_nothing_beats():
    from warp_pd.study import pareto_front

    # (cost, error): 1 beats 3 (cheaper and more accurate); 0, 1, 2 each win somewhere
    points = [(1.0, 0.5), (2.0, 0.1), (4.0, 0.01), (3.0, 0.2)]
    assert pareto_front(points) == [0, 1, 2]


def test_the_terminal_table_fits_80_columns():
    from warp_pd.study import terminal_table

    rows = [{"case": f"00{k}-spacing_m=0.0125-dt_fraction=0.5-micromodulus=parabolic", "wall_s": 12.5 * k,
             "wave_speed_m_s_error": 0.1 / k, "stiffness_N_per_m_error": 0.2 / k, "probe_velocity_m_s_error": None,
             "P_fail_N_error": 0.05} for k in range(1, 6)]
    table = terminal_table(rows)
    assert max(len(line) for line in table.splitlines()) <= 80
    assert "wave speed" in table and "10 %" in table and "     5  spacing_m=0.0125" in table
