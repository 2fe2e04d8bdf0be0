"""``railmdo contact`` as a user runs it (the README's contact-geometry snippet runs in
tests/e2e/test_docs_snippets.py with the others)."""

import json

import pytest
from cli_runner import railmdo


def test_contact_json_table_and_plot(tmp_path):
    r = railmdo(
        "contact", "--wheel", "S1002", "--rail", "60E1", "--inclination", "1:40",
        "--plot", "contact.png", "--json", cwd=tmp_path,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    eq = out["equivalent_conicity"]
    assert eq["amplitude_m"] == pytest.approx([k * 1e-3 for k in range(1, 9)])
    assert all(0 < v < 2 for v in eq["tan_gamma_e"])
    assert out["inclination"] == pytest.approx(1 / 40)
    assert (tmp_path / "contact.png").stat().st_size > 10_000
    table = (tmp_path / "contact.csv").read_text().splitlines()
    assert table[0].startswith("y_m,delta_r_m,")
    assert len(table) == 302  # header + 301 shifts (-15 ... 15 mm by 0.1 mm)


def test_contact_text(tmp_path):
    r = railmdo("contact", "--inclination", "1/20", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "inclination 1:20" in r.stdout and "equivalent conicity (EN 15302 Annex B)" in r.stdout
    assert "3 mm" in r.stdout


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--wheel", "S1003"], "wheel: unknown profile 'S1003'"),
        (["--rail", "missing.csv"], "cannot read the profile file"),
        (["--inclination", "1:5"], "inclination: must be >= 0 and <= 0.0625"),
        (["--inclination", "steep"], "--inclination 'steep': expected 1:N"),
        (["--gauge", "1435"], "gauge: must be >= 1 and <= 1.7 m"),
        (["--flange-back", "1.42"], "flange_back: must be > gauge - 0.15 m and < gauge - 0.03 m"),
        (["--smoothing", "5"], "smoothing: must be >= 0 and <= 0.1 mm"),
        (["--plot", "no/such/dir/c.png"], "does not exist"),
    ],
)
def test_bad_input_is_one_line(tmp_path, monkeypatch, capsys, args, message):
    """In process (the console script's ``main``): one line on stderr, exit 2, before any
    table is computed."""
    from railmdo.mdo.rail.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["contact", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1, err
