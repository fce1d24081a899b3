"""Sensitivities of the paper's model: the implicit function theorem against central
differences of the exact solver, the constraints' derivatives, NaN with reasons."""

import numpy as np
import pytest

import dws_nb
from dws_nb.exercises import upright_camber
from dws_nb.paper import BASELINE, PARAMETER_NAMES, POINTS, UNKNOWNS, solve_paper
from dws_nb.paper.sensitivity import CAMBER, paper_sensitivity

#: central-difference step (units or rad) and tolerance: the kernel's residual is ~1e-15
#: units, so the difference carries ~1e-10 of round-off; truncation is ~1e-12
STEP = 1e-6
TOL = 1e-8
#: near gimbal lock some derivatives reach ~60 rad/unit and curve fast (the difference's
#: truncation is then ~1e-9 relative)
REL = 1e-8


@pytest.mark.parametrize("overrides", [{}, {"beta": -0.7}, {"beta": 0.1, "xUprightS": 0.8, "tzcr": 1.3},
                                       {"xUCAout": 1.4, "yUprightS": 0.6}])
def test_derivatives_match_central_differences_of_the_exact_solver(overrides):
    S = paper_sensitivity(**overrides)
    assert S.reason == "" and S.solution.status == "ok" and S.parameters == PARAMETER_NAMES
    params = dict(BASELINE, **overrides)
    for j, name in enumerate(PARAMETER_NAMES):
        plus = solve_paper(params, previous=S.solution.unknowns, **{name: params[name] + STEP})
        minus = solve_paper(params, previous=S.solution.unknowns, **{name: params[name] - STEP})
        fd = [(plus.unknowns[u] - minus.unknowns[u]) / (2 * STEP) for u in UNKNOWNS]
        np.testing.assert_allclose(S.d_unknowns[:, j], fd, rtol=REL, atol=TOL, err_msg=name)
        for pt in POINTS:
            np.testing.assert_allclose(S.point(pt)[name], (plus.points[pt] - minus.points[pt]) / (2 * STEP),
                                       rtol=REL, atol=TOL, err_msg=f"{pt} {name}")
        fd_c = (upright_camber(plus.points) - upright_camber(minus.points)) / (2 * STEP)
        assert S.d_camber[j] == pytest.approx(fd_c, abs=TOL), name
        assert S.unknown("beta_cuc")[name] == S.d_unknowns[0, j]


def test_the_constraints_hold_to_first_order():
    """UprightU moves exactly as UCAout and UprightS as Rodout, for every parameter."""
    S = paper_sensitivity()
    np.testing.assert_allclose(S.d_points["UprightU"], S.d_points["UCAout"], rtol=0, atol=1e-13)
    np.testing.assert_allclose(S.d_points["UprightS"], S.d_points["Rodout"], rtol=0, atol=1e-13)
    # the chassis mounts move only with their own translations
    d = S.point("Rodin")
    for name in PARAMETER_NAMES:
        want = {"txcr": [1, 0, 0], "tycr": [0, 1, 0], "tzcr": [0, 0, 1]}.get(name, [0, 0, 0])
        assert d[name].tolist() == want, name
    assert S.camber == pytest.approx(upright_camber(S.solution.points))


def test_arrays_broadcast_and_infeasible_elements_are_nan_with_the_message():
    S = paper_sensitivity(beta=np.array([-0.4, 0.1, 2.0]))
    one = paper_sensitivity(beta=0.1)
    assert S.d_unknowns.shape == (3, 6, 22) and S.d_points["UprightS"].shape == (3, 3, 22)
    np.testing.assert_allclose(S.d_unknowns[1], one.d_unknowns, rtol=0, atol=1e-12)
    assert np.all(np.isnan(S.d_unknowns[2])) and np.all(np.isnan(S.d_camber[2])) and np.isnan(S.camber[2])
    assert S.reason[:2] == ["", ""] and S.reason[2].startswith("Infeasible: the upper loop")


def test_a_toggle_is_nan_with_the_solvers_reason():
    """The tie rod at its shortest reach: the loop is at a toggle, the rates are infinite."""
    from dws_nb.exercises.paper_tasks import _tie_rod_reach

    S = paper_sensitivity(xRodout=_tie_rod_reach(dict(BASELINE))[0])
    assert S.solution.status == "singular" and S.condition > 1e6
    assert np.all(np.isnan(S.d_unknowns)) and np.all(np.isnan(S.d_camber)) and "toggle" in S.reason


def test_ranked_for_the_tornado():
    S = paper_sensitivity()
    top = S.ranked(CAMBER, 5)
    assert len(top) == 5 and abs(top[0][1]) >= abs(top[-1][1])
    assert dict(S.ranked(CAMBER, None))["beta"] == S.d_camber[PARAMETER_NAMES.index("beta")] < 0
    assert S.ranked("beta_cr", 1)[0][1] == pytest.approx(np.abs(S.d_unknowns[4]).max() *
                                                         np.sign(S.ranked("beta_cr", 1)[0][1]))
    with pytest.raises(ValueError, match="quantity must be one of the unknowns"):
        S.ranked("toe")
    with pytest.raises(ValueError, match="not one of the paper's unknowns"):
        S.unknown("beta")
    with pytest.raises(ValueError, match="single parameter set"):
        paper_sensitivity(beta=np.array([0.0, 0.1])).ranked(CAMBER)
    with pytest.raises(ValueError, match="unknown parameter 'xx'"):
        paper_sensitivity(xx=1.0)


def test_public_api():
    assert dws_nb.paper_sensitivity is paper_sensitivity
