"""The report's root loci: tracked branches with their mode names kept through the run
folder's data files (no pickles) and drawn as named lines."""

from railmdo.mdo.rail.rail_study import RailStudy
from railmdo.mdo.rail.report import plots
from railmdo.mdo.rail.report.details import compute_details, load_details, save_details


def test_root_loci_keep_their_mode_names_and_draw_named_branches(tmp_path):
    s = RailStudy.from_arguments(
        disciplines=["stability"],
        design={"variables": ["k1y"]},
        utility={"weight_sets": [[0, 0, 1]]},
        progress=None,
    )
    details = compute_details(s, {"nominal": {v.name: v.nominal for v in s.variables()}})
    save_details(tmp_path, details)
    back = load_details(tmp_path)["nominal"]["stability"]
    tracked = details["nominal"]["stability"]
    assert back.labels.shape == back.eigenvalues.shape
    assert (back.labels == tracked.labels).all()
    assert tracked.critical_mode in set(back.labels.ravel())
    path = plots.plot_root_loci(load_details(tmp_path), tmp_path)
    assert path.name == "root_loci.png" and path.stat().st_size > 10_000
