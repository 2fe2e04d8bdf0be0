"""The curving model's faster evaluations against its generic one: the straight-line
(traced) forces, the vectorized forces over many states, the difference Jacobian, and the
settled state's Newton solution against the quasi-static route's global solver."""

import numpy as np
import pytest
from railmdo.adapters import reference_curving as rc
from railmdo.vehiclemodels.curving_model import CurvingOptions, NumpyOps, _FloatOps
from railmdo.vehiclemodels.tracing import TraceOps, compile_function
from railmdo.vehiclemodels.track import CurveCase
from railmdo.vehiclemodels.vehicle import load_vehicle


@pytest.fixture(scope="module")
def model():
    return rc.build(load_vehicle("he_mcphee_2005"), CurveCase(), 25.0, CurvingOptions())


def _states(n, seed=0):
    """Random states around the track: wheelsets in and out of flange contact (clearance
    8 mm), bump stops engaged (car body offset against the bogies)."""
    rng = np.random.default_rng(seed)
    q, qd = rng.normal(size=(n, 21)) * 4e-3, rng.normal(size=(n, 21)) * 2e-2
    q[:, 9] += rng.choice([-0.012, 0.0, 0.012], size=n)  # the leading wheelset's flanges
    q[:, 0] += rng.choice([-0.06, 0.0, 0.06], size=n)  # the car body against its bump stops
    return q, qd


def test_compiled_and_vectorized_forces_equal_the_generic_ones(model):
    """The same operations: equal to round-off, in the tangent, the transition and the
    curve, with and without flange contact and bump-stop force."""
    q, qd = _states(24)
    times = np.linspace(0.0, model.end_time, len(q))
    generic = np.array(
        [model._forces(t, a, b, _FloatOps, _FloatOps) for t, a, b in zip(times, q, qd, strict=True)]
    )
    compiled = np.array([model.forces(t, a, b) for t, a, b in zip(times, q, qd, strict=True)])
    scale = np.abs(generic).max(axis=1, keepdims=True)
    assert np.abs(compiled - generic).max() <= 1e-13 * scale.max()
    batch = model.forces(times[12], q.T, qd.T)
    one = np.array(
        [model._forces(times[12], a, b, NumpyOps, _FloatOps) for a, b in zip(q, qd, strict=True)]
    )
    np.testing.assert_allclose(batch.T, one, rtol=1e-13, atol=1e-9)


def test_difference_jacobian_both_ways_and_against_central_differences(model):
    q, qd = _states(1, seed=3)
    t = 6.0
    f1, J1 = model.force_jacobian(t, q[0], qd[0])
    f2, J2 = model.force_jacobian(t, q[0], qd[0], vectorized=False)
    np.testing.assert_allclose(f1, f2, rtol=1e-12)
    np.testing.assert_allclose(J1, J2, rtol=1e-6, atol=1e-6 * np.abs(J1).max())
    # against central differences of one column, the leading wheelset's lateral coordinate
    h = 1e-7
    x = np.concatenate([q[0], qd[0]])
    plus, minus = x.copy(), x.copy()
    plus[9] += h
    minus[9] -= h
    central = (model.forces(t, plus[:21], plus[21:]) - model.forces(t, minus[:21], minus[21:])) / (
        2 * h
    )
    np.testing.assert_allclose(J1[:, 9], central, rtol=1e-4, atol=1e-4 * np.abs(central).max())


def test_settled_newton_solution_is_the_quasi_static_one(model):
    """From a state near the settled one (the quasi-static solution disturbed by 0.1 mm and
    0.1 mrad, rates 1e-4), Newton's method lands on the global solver's solution."""
    q_qs, qd_qs = model.quasi_static()
    rng = np.random.default_rng(1)
    q0 = q_qs + np.r_[rng.normal(size=17) * 1e-4, np.zeros(4)]
    qd0 = qd_qs + rng.normal(size=21) * 1e-4
    q, qd = model.settled_solution(q0, qd0)
    np.testing.assert_allclose(q[:17], q_qs[:17], rtol=0, atol=1e-10)
    np.testing.assert_allclose(qd, qd_qs, rtol=0, atol=1e-9)


def test_tracing_folds_constants_shares_subexpressions_and_refuses_branches():
    def f(x, v):
        a = TraceOps.maximum(x - 1.0, 0.0)
        return [a * v[0] + a * v[0], 2.0 * 3.0 + v[1] * 0.0, TraceOps.norm(TraceOps.vector(v))]

    fn, source = compile_function(f, (0, 2))
    assert fn(3.0, [2.0, 5.0]) == [8.0, 6.0, pytest.approx(np.hypot(2.0, 5.0))]
    assert fn(0.5, [2.0, 5.0])[0] == 0.0
    lines = [line.strip() for line in source.splitlines() if line.startswith("    v")]
    assert sum(line.endswith("* a1_0") and "a1_0 *" not in line for line in lines) == 1  # a v0
    assert len(lines) == 8  # sub, max, a v0 (once), its sum, two squares, their sum, sqrt
    assert ", 6.0, " in source.splitlines()[-1]  # 2 * 3 + v1 * 0 folded to 6

    def branching(x):
        return [x if x > 0 else -x]

    with pytest.raises(TypeError, match="ops namespace"):
        compile_function(branching, (0,))


def test_compiled_spin_moments_equal_the_generic_wheelset_forces(model):
    """The quasi-static route's inner solve reads each wheelset's spin moment from straight-line
    code: the same as :meth:`CurvingModel.wheelset` with plain floats, flanging or not."""
    rng = np.random.default_rng(5)
    for w in range(4):
        for _ in range(6):
            t = float(rng.uniform(0.0, model.end_time))
            y, psi = rng.normal() * 6e-3 + rng.choice([-0.011, 0.011]), rng.normal() * 3e-3
            rate, loads = rng.normal() * 0.5, tuple(rng.uniform(3e4, 7e4, 2))
            g = model.wheelset(w, t, y, psi, 0.0, 0.0, 0.0, rate, _FloatOps, loads)
            compiled = model.compiled_spin_moments[w](t, y, psi, rate, *loads)[0]
            assert compiled == pytest.approx(g["generalized"][2], rel=1e-13, abs=1e-9)


def test_settled_tail_falls_back_to_the_global_solver(model, monkeypatch):
    """Should Newton fail from the settled state, the tail is the global solver's solution."""
    q_qs, qd_qs = model.quasi_static()
    t = np.array([14.0, 14.01])
    q, qd = np.repeat(q_qs[None], 2, axis=0), np.repeat(qd_qs[None], 2, axis=0)

    def fail(*args):
        raise RuntimeError("no convergence")

    monkeypatch.setattr(type(model), "settled_solution", fail)
    times, q_all, qd_all = model.settled_tail(t, q, qd)
    assert times[-1] == pytest.approx(model.end_time) and len(times) == len(q_all)
    np.testing.assert_allclose(q_all[-1, :17], q_qs[:17], atol=1e-10)
    np.testing.assert_allclose(qd_all[-1], qd_qs, atol=1e-9)
