"""The wrong backends the plug-in trial of issue 16 found passing the suite, and the correct one
it failed: each is now a failing (or, for the correct one, passing) report at the suite's
tolerances, the message naming the capability, the vehicle or speed, and what differs.

Every wrong backend subclasses the reference backend and changes one thing; the lateral ones
declare only ``lateral`` (their ride and curving checks would only repeat the reference's).
"""

from __future__ import annotations

import dataclasses
import time
import warnings

import numpy as np
import pytest
from railmdo.adapters.conformance import (
    ConformanceWarning,
    assert_conforms,
    conformance_report,
    conformance_vehicles,
)
from railmdo.adapters.conformance.compare import geometric_scale
from railmdo.adapters.exudyn_backend import ExudynBackend
from railmdo.adapters.reference import ReferenceBackend
from railmdo.vehiclemodels.curving_model import CURVING_COORDINATES
from railmdo.vehiclemodels.port import BackendBase, Capability
from railmdo.vehiclemodels.ride import RideOptions, carbody_from_options
from railmdo.vehiclemodels.vehicle import load_vehicle

NOMINAL_KX = load_vehicle("he_mcphee_2005").primary.kx


def _text(report) -> str:
    return "\n".join(str(f) for f in report.findings)


def _one_finding(backend):
    """The single finding of a backend's failing conformance report (and the report)."""
    report = conformance_report(backend)
    assert not report.ok
    (finding,) = report.findings
    return finding, report


class LateralReference(ReferenceBackend):
    name = "lateral_only"
    capabilities = frozenset({Capability.LATERAL})


class VerticalReference(ReferenceBackend):
    name = "vertical_only"
    capabilities = frozenset({Capability.VERTICAL})
    lateral_matrices = BackendBase.lateral_matrices  # refuses: not declared


class CurvingExudyn(ExudynBackend):
    """Exudyn's curving (it conforms, and runs in a fraction of the reference's time)."""

    name = "curving_only"
    capabilities = frozenset({Capability.CURVING})
    lateral_matrices = BackendBase.lateral_matrices  # refuse: not declared
    mass_matrix = BackendBase.mass_matrix


class Sleeping(LateralReference):
    """Right, but slow: each call sleeps (5 s in the trial; 0.3 s is 30 times the reference)."""

    name = "sleeping"

    def lateral_matrices(self, vehicle):
        time.sleep(0.3)
        return dataclasses.replace(super().lateral_matrices(vehicle), backend=self.name)


class RaisesAboveConicity(LateralReference):
    name = "raises_above_conicity"

    def lateral_matrices(self, vehicle):
        if vehicle.wheel_rail.conicity > 0.2:
            raise ValueError("conicity above 0.2 not supported")
        return dataclasses.replace(super().lateral_matrices(vehicle), backend=self.name)


class NanBelowNominalKx(LateralReference):
    name = "nan_below_kx"

    def lateral_matrices(self, vehicle):
        m = dataclasses.replace(super().lateral_matrices(vehicle), backend=self.name)
        if vehicle.primary.kx < NOMINAL_KX:
            K0 = m.K0.copy()
            K0[9, 9] = np.nan
            m = dataclasses.replace(m, K0=K0)
        return m


class IgnoresCarbody(VerticalReference):
    """Builds the default car body whatever it is given (and says it used the given one)."""

    name = "ignores_carbody"

    def vertical_matrices(self, vehicle, carbody=None):
        m = super().vertical_matrices(vehicle, carbody_from_options(vehicle, RideOptions()))
        return dataclasses.replace(m, carbody=carbody, backend=self.name)


class NoisyRide(VerticalReference):
    """A correct ride model with finite-difference noise of 1e-7 (scaled by the diagonal)."""

    name = "noisy_ride"

    def vertical_matrices(self, vehicle, carbody=None):
        m = super().vertical_matrices(vehicle, carbody)
        rng = np.random.default_rng(7)

        def noisy(a):
            e = rng.standard_normal(a.shape)
            return a + 1e-7 * (e + e.T) / 2 * geometric_scale(np.diag(a))

        return dataclasses.replace(m, M=noisy(m.M), K=noisy(m.K), C=noisy(m.C), backend=self.name)


class NanAt25(CurvingExudyn):
    name = "nan_at_25"

    def simulate_curving(self, vehicle, track, speed, options):
        history = super().simulate_curving(vehicle, track, speed, options)
        if speed == 25.0:
            q = history.q.copy()
            q[-1, 0] = np.nan
            history = dataclasses.replace(history, q=q)
        return dataclasses.replace(history, backend=self.name)


CARBODY_ROLL = CURVING_COORDINATES.index("carbody.roll")
BOGIE_ROLL = CURVING_COORDINATES.index("bogie1.roll")


class SwappedRolls(CurvingExudyn):
    """Car body and front bogie rolls swapped in the history (the indices computed from the
    wheelsets, unchanged, still agree)."""

    name = "swapped_rolls"

    def simulate_curving(self, vehicle, track, speed, options):
        history = super().simulate_curving(vehicle, track, speed, options)
        order = list(range(history.q.shape[1]))
        order[CARBODY_ROLL], order[BOGIE_ROLL] = BOGIE_ROLL, CARBODY_ROLL
        return dataclasses.replace(
            history, q=history.q[:, order], qdot=history.qdot[:, order], backend=self.name
        )


def test_slow_backend_gets_a_timing_warning():
    report = conformance_report(Sleeping())
    assert report.ok, report.format()  # slow is not wrong ...
    (warning,) = report.warnings  # ... but it is said
    assert warning.startswith("lateral_matrices costs 3") and "times the reference's" in warning
    assert "timing (median per call): lateral_matrices 3" in report.format()
    assert "warning: lateral_matrices costs" in report.format()
    with pytest.warns(ConformanceWarning, match="'sleeping': lateral_matrices costs"):
        assert_conforms(Sleeping())


def test_correct_backend_has_a_timing_line_and_no_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error", ConformanceWarning)
        report = assert_conforms(LateralReference())
    assert not report.warnings
    assert "lateral_matrices" in report.timing and "(reference " in report.timing


def test_raising_above_conicity_is_caught_on_the_high_corner():
    finding, report = _one_finding(RaisesAboveConicity())
    assert finding.vehicles == ("box_high",), report.format()
    assert "raised ValueError in lateral_matrices" in finding.message
    assert "conicity above 0.2 not supported" in finding.message


def test_nan_below_nominal_kx_is_caught_on_the_low_corner():
    assert conformance_vehicles()["box_low"].primary.kx < NOMINAL_KX
    finding, report = _one_finding(NanBelowNominalKx())
    assert "box_low" in finding.vehicles and "he_mcphee_2005" not in finding.vehicles
    assert "K0: shape (17, 17) or non-finite entries" in finding.message


def test_design_box_corners_and_conicity_range():
    vehicles = conformance_vehicles()
    nominal = vehicles["he_mcphee_2005"]
    low, high = vehicles["box_low"], vehicles["box_high"]
    assert (low.wheel_rail.conicity, high.wheel_rail.conicity) == (0.05, 0.40)
    for path in ("primary.kx", "secondary.cy", "carbody.mass", "wheelset.Izz"):
        section, field = path.split(".")
        value = getattr(getattr(nominal, section), field)
        assert getattr(getattr(low, section), field) == pytest.approx(0.8 * value)
        assert getattr(getattr(high, section), field) == pytest.approx(1.2 * value)
    # a bogie yaw inertia 20 % up would break the triangle inequality: the default design
    # space bounds it there (Izz <= Ixx + Iyy), so the corner is a possible, flat frame
    frame = nominal.bogie_frame
    assert high.bogie_frame.Izz == pytest.approx(frame.Ixx + frame.Iyy)
    assert frame.Izz < high.bogie_frame.Izz < 1.2 * frame.Izz


def test_ride_model_ignoring_the_car_body_is_caught():
    report = conformance_report(IgnoresCarbody())
    assert not report.ok
    text = _text(report)
    assert "car body at 10 Hz bending: K differs from reference" in text, report.format()
    assert "car body at 10 Hz bending: A_R = " in text
    assert "default car body" not in text  # right when given the default


def test_ride_model_with_finite_difference_noise_passes():
    report = conformance_report(NoisyRide())
    assert report.ok, report.format()


def test_curving_conforms_on_the_base_of_the_wrong_ones():
    assert conformance_report(CurvingExudyn()).ok


def test_curving_nan_at_25_m_s_is_caught():
    finding, report = _one_finding(NanAt25())
    assert finding.vehicles == ("he_mcphee_2005 @ 25 m/s",), report.format()
    # the analysis itself refuses the non-finite states now (issue 16 item 6), naming them
    assert "non-finite" in finding.message


def test_curving_with_swapped_rolls_is_caught_by_the_history():
    report = conformance_report(SwappedRolls())
    assert not report.ok
    text = _text(report)
    assert "curving history differs from the reference in 2 coordinates" in text, report.format()
    assert "carbody.roll" in text and "bogie1.roll" in text
    assert "peak angle of attack" not in text  # the indices alone would not have seen it


KNOWN_THOROUGH_FINDING = pytest.mark.xfail(
    strict=True,
    reason="random_3 (conicity 0.47) at 25 m/s, still oscillating at the curve's end: end "
    "angles of attack of wheelsets 3, 4 differ from the reference by 1.1 % and 1.3 % of the "
    "largest (tolerance 1 %); the histories agree to 4e-3. Reported with issue 16.",
)


@pytest.mark.slow
@pytest.mark.parametrize(
    "name", [pytest.param("exudyn", marks=KNOWN_THOROUGH_FINDING), "reference"]
)
def test_builtin_backends_pass_the_thorough_suite(name):
    """Random designs over the box, curving on every vehicle at both speeds (minutes)."""
    from railmdo.adapters import get_backend

    report = conformance_report(get_backend(name), thorough=True)
    assert report.ok, report.format()
    assert report.thorough and any("random_6 @ 30 m/s" in c for c in report.checked)
