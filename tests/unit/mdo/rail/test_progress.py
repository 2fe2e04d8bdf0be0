"""The rail study's progress lines: run i of N, and a study-wide ETA from the study's clock."""

import io
import math

import pytest
from railmdo.mdo.rail.progress import StudyClock, StudyProgress, run_budget


class _Optimizer:
    islands, population, generations, polish_iterations = 2, 10, 4, 2


def test_run_budget_counts_every_individual_or_the_polish_stencil():
    assert run_budget(_Optimizer, "weights", 29) == 2 * 10 * (4 + 1)
    assert run_budget(_Optimizer, "polish", 29) == (2 + 1) * (29 + 1)


def test_study_eta_is_the_runs_eta_plus_later_budgets_at_the_measured_rate(monkeypatch):
    now = [100.0]
    monkeypatch.setattr("railmdo.mdo.rail.progress.time.monotonic", lambda: now[0])
    clock = StudyClock([100, 50, 100, 50], start=100.0)  # two weight sets and their polish
    now[0] = 110.0  # 10 s for the 40 designs the first run asked so far: 0.25 s a design
    assert clock.eta(1, 40, 15.0) == pytest.approx(15.0 + 0.25 * (50 + 100 + 50))
    clock.asked_before = 100  # the first run finished: 100 asked
    now[0] = 130.0  # 30 s for 100 + 50 designs: 0.2 s a design
    assert clock.eta(2, 50, 0.0) == pytest.approx(0.2 * (100 + 50))
    assert clock.eta(4, 50, 3.0) == pytest.approx(3.0)  # the last run: its own ETA
    assert math.isnan(StudyClock([10]).eta(1, 0, 5.0))  # nothing measured yet


def test_lines_name_the_run_and_the_study_eta(tmp_path):
    stream = io.StringIO()
    clock = StudyClock([10, 10, 10])
    sink = StudyProgress("w1-1-2", tmp_path / "store.sqlite", stream, None, (2, 3), clock)
    sink.note("starting (weights, ga)")
    sink.generation(1, 4, 10, 0, 1.5, 2.0, 6.0)
    lines = stream.getvalue().splitlines()
    assert lines[0] == "run 2/3 w1-1-2: starting (weights, ga)"
    assert lines[1].startswith("run 2/3 w1-1-2: generation 1/4  evaluations 10")
    assert "  eta 0:06  study eta 0:0" in lines[1]
    sink.close()
    assert clock.asked_before == 10  # the next run's rate counts this run's designs
