"""One command line: ``--version``; every option's help gives its default; a speed in m/s has
its km/h twin; ``--backend`` lists (and takes) only backends offering what the command needs;
``railmdo stability`` writes a figure only when asked and says when it replaced one."""

import argparse
import subprocess

import pytest
from railmdo.mdo.rail.cli import _parser, main

from railmdo import __version__

FAST = ("--backend", "reference", "--n-speeds", "5", "--speed-range", "70", "100")


def _commands() -> dict[str, argparse.ArgumentParser]:
    sub = next(a for a in _parser()._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def _run(capsys, monkeypatch, cwd, *args):
    monkeypatch.chdir(cwd)
    code = main(list(args))
    out = capsys.readouterr()
    return subprocess.CompletedProcess(args, code, out.out, out.err)


def test_version(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"railmdo {__version__}"


def test_every_option_help_states_its_default():
    missing = []
    for name, parser in _commands().items():
        for a in parser._actions:
            if not a.option_strings or a.help == argparse.SUPPRESS:
                continue
            if isinstance(a, (argparse._HelpAction, argparse._StoreTrueAction)):
                continue  # a flag: off unless given
            if "default" not in (a.help or "") and "required" not in (a.help or ""):
                missing.append(f"railmdo {name} {a.option_strings[0]}")
    assert missing == []


def test_every_speed_in_m_s_has_its_km_h_twin_and_excludes_it():
    for name, parser in _commands().items():
        options = {o: a for a in parser._actions for o in a.option_strings}
        for option in [o for o in options if o.startswith("--speed") and "kmh" not in o]:
            if option in ("--speed-tolerance",):
                continue  # a tolerance, not a speed to enter
            twin = f"{option}-kmh"
            assert twin in options, f"railmdo {name} {option} has no {twin}"
            group = next(
                g for g in parser._mutually_exclusive_groups if options[option] in g._group_actions
            )
            assert options[twin] in group._group_actions, f"railmdo {name} {option} / {twin}"


def test_backend_help_lists_the_backends_offering_the_capability(capsys):
    inertia = _commands()["inertia"].format_help()
    assert "offering mass_matrix: exudyn (default" in " ".join(inertia.split())
    stability = " ".join(_commands()["stability"].format_help().split())
    assert "offering lateral: exudyn, reference (default exudyn)" in stability


def test_a_backend_lacking_the_capability_is_one_line_naming_those_that_offer_it(
    capsys, monkeypatch, tmp_path
):
    out = _run(capsys, monkeypatch, tmp_path, "inertia", "--backend", "reference")
    assert out.returncode == 2
    assert out.stderr == (
        "railmdo: error: backend 'reference' cannot compute 'mass_matrix' (it offers: "
        "curving, lateral, vertical); backends offering it: exudyn\n"
    )
    out = _run(capsys, monkeypatch, tmp_path, "stability", "--backend", "nope")
    assert out.returncode == 2 and out.stderr.startswith("railmdo: error: backend: unknown name")


def test_stability_writes_a_plot_only_when_asked_and_says_when_it_replaces_one(
    capsys, monkeypatch, tmp_path
):
    out = _run(capsys, monkeypatch, tmp_path, "stability", *FAST)
    assert out.returncode == 0, out.stderr
    assert list(tmp_path.iterdir()) == [] and "plot:" not in out.stdout
    out = _run(capsys, monkeypatch, tmp_path, "stability", *FAST, "--plot", "locus.png")
    assert out.stdout.splitlines()[-1] == "plot: locus.png"
    first = (tmp_path / "locus.png").stat().st_mtime_ns
    out = _run(capsys, monkeypatch, tmp_path, "stability", *FAST, "--plot", "locus.png")
    assert out.stdout.splitlines()[-1] == "plot: locus.png (replaced the existing file)"
    assert (tmp_path / "locus.png").stat().st_mtime_ns >= first


def test_ride_says_when_its_figure_replaced_a_file(capsys, monkeypatch, tmp_path):
    (tmp_path / "ride.png").write_bytes(b"old")
    out = _run(capsys, monkeypatch, tmp_path, "ride", "--backend", "reference", "--plot", ".")
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines()[-1] == "plot: ride.png (replaced the existing file)"
    assert (tmp_path / "ride.png").read_bytes()[:4] == b"\x89PNG"
