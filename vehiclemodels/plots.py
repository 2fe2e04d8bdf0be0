"""Figures of the vehicle models' results (matplotlib, imported on demand, Agg backend)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

#: km/h per m/s, for the speed axes.
KMH = 3.6

if TYPE_CHECKING:  # pragma: no cover
    from railmdo.vehiclemodels.stability import StabilityResult


def _figure(**kwargs):
    """A matplotlib Figure outside pyplot: no global state, no backend switch, nothing left open
    (it renders to files with the Agg canvas and still displays in notebooks)."""
    from matplotlib.figure import Figure

    return Figure(**kwargs)


#: The file a plot goes to when given a folder, and the format of a name without a suffix.
DEFAULT_PLOT_NAME = "stability.png"


def supported_formats() -> tuple[str, ...]:
    """File suffixes (without the dot) matplotlib can write, e.g. ``("eps", "pdf", "png", ...)``."""
    return tuple(sorted(_figure().canvas.get_supported_filetypes()))


def figure_file(path: str | Path) -> Path:
    """The file a figure saved to ``path`` lands in: ``DIR/stability.png`` for an existing
    folder, ``name.png`` for a name without a suffix (matplotlib's own rule), else ``path``.

    Raises ``ValueError`` naming the supported formats when the suffix is not one of them.
    """
    path = Path(path)
    if path.is_dir():
        return path / DEFAULT_PLOT_NAME
    if not path.suffix:
        return path.with_name(path.name + ".png")
    fmt = path.suffix[1:].lower()
    if fmt not in supported_formats():
        raise ValueError(
            f"{path}: unsupported plot format {fmt!r}; supported: {', '.join(supported_formats())}"
        )
    return path


#: Body names and coordinate names of the mode-shape chart, in the order of
#: :data:`~railmdo.vehiclemodels.layout.BODY_NAMES` and the coordinates' own names.
PARTICIPATION_BODIES = (
    "car body",
    "bogie 1",
    "bogie 2",
    "wheelset 1",
    "wheelset 2",
    "wheelset 3",
    "wheelset 4",
)
PARTICIPATION_MOTIONS = (("y", "lateral"), ("yaw", "yaw"), ("roll", "roll"))


def _speed_index(speeds: np.ndarray, speed: float) -> int:
    """Index of the computed speed nearest ``speed`` (m/s)."""
    return int(np.argmin(np.abs(np.asarray(speeds) - speed)))


def shown_mode(result: StabilityResult) -> tuple[int, int] | None:
    """``(branch, speed index)`` of the mode the stability figure details: the critical branch
    at the computed speed nearest V_c; without a crossing, the least-damped oscillating branch
    at the top speed (at the first speed when unstable there). None when not tracked."""
    if not result.tracked or result.eigenvectors is None:
        return None
    if result.critical_branch is not None and result.critical_speed is not None:
        return result.critical_branch, _speed_index(result.speeds, result.critical_speed)
    k = 0 if result.unstable_at_start else len(result.speeds) - 1
    values = result.eigenvalues[k]
    real = np.where(values.imag > 1e-6, values.real, -np.inf)
    return int(np.argmax(real)), k


def mode_participation(result: StabilityResult, branch: int, speed_index: int) -> np.ndarray:
    """Kinetic-energy share of each body and motion in one mode, (7, 3) by
    :data:`PARTICIPATION_BODIES` x :data:`PARTICIPATION_MOTIONS` (lateral, yaw, roll), summing
    to 1; NaN where the model has no such coordinate (wheelset roll).

    The share of coordinate i is Re(conj(v_i) (M v)_i) over the velocity part v of the state
    eigenvector (clipped at 0, as the mode names take it), so lateral (m) and angular (rad)
    motions are compared in one unit, J.
    """
    from railmdo.vehiclemodels.layout import LATERAL_COORDINATES

    M = result.mass_matrix
    n = M.shape[0]
    v = result.eigenvectors[speed_index, n:, branch]
    energy = np.clip(np.real(v.conj() * (M @ v)), 0.0, None)
    shares = np.full((len(PARTICIPATION_BODIES), len(PARTICIPATION_MOTIONS)), np.nan)
    motions = [m for m, _ in PARTICIPATION_MOTIONS]
    for i, (body, coordinate) in enumerate(LATERAL_COORDINATES):
        shares[body, motions.index(coordinate)] = energy[i]
    return shares / np.nansum(shares)


def _crossing_text(result: StabilityResult) -> str:
    return (
        f"V_c = {result.critical_speed:.2f} m/s ({result.critical_speed_kmh:.1f} km/h)\n"
        f"f = {result.critical_frequency_hz:.2f} Hz, {result.critical_mode}"
    )


def stability_figure(
    result: StabilityResult, path: str | Path | None = None, title: str | None = None
):
    """Root locus, its zoom near the critical crossing, damping ratio versus speed (m/s below,
    km/h above) and the mode shape of the critical mode (body participation), one colour per
    mode name in every panel.

    Each oscillating branch is a line from its lowest speed (circle) to its highest (triangle),
    named in the legend and at its end; the critical branch is drawn thicker and carries speed
    marks (km/h) in the zoom. The critical crossing is starred with V_c and its frequency in
    the locus (real part 0, f_c) and in the damping panel (V_c, zeta 0). ``title`` names the
    design shown (e.g. ``"nominal"``, ``"best w1-1-2"``); the vehicle's name is used without
    it. Returns the figure; saves it when ``path`` is given (see :func:`figure_file` for the
    file a folder or a name without a suffix gives; the suffix picks the format).
    """
    from matplotlib import colormaps

    fig = _figure(figsize=(16, 9), layout="constrained")
    grid = fig.add_gridspec(2, 3, height_ratios=[1.5, 1.0])
    ax_locus, ax_zoom, ax_damp = (fig.add_subplot(grid[0, i]) for i in range(3))
    ax_shape = fig.add_subplot(grid[1, :])
    values, speeds = result.eigenvalues, result.speeds
    freq, zeta = values.imag / (2 * np.pi), result.damping_ratios
    # branches in the upper half-plane at most speeds (a real pair at low speed may split later)
    oscillating = [j for j in range(values.shape[1]) if np.mean(values[:, j].imag > 1e-6) > 0.5]
    if not result.tracked:  # no branches: columns are sorted by real part, draw points only
        oscillating = []
        upper = values.imag > 1e-6
        every = np.broadcast_to(speeds[:, None], values.shape)
        for ax in (ax_locus, ax_zoom):
            ax.plot(values.real[upper], freq[upper], ".", ms=3, color="C0", label="untracked")
        ax_damp.plot(every[upper], zeta[upper], ".", ms=3, color="C0")
    names = result.branch_names
    cmap = colormaps["tab10"]
    colours = {}
    for j in oscillating:
        colours.setdefault(names[j], cmap(len(colours) % 10))
    critical = result.critical_branch if result.tracked else None
    for j in oscillating:
        ax_damp.plot(
            speeds, zeta[:, j], "-", color=colours[names[j]], lw=2.2 if j == critical else 1.1
        )
    xlo, xhi = _locus_limits(values, oscillating)
    zoom = _zoom_limits(result, xhi)
    _draw_branches(ax_locus, result, oscillating, colours, (xlo, xhi), legend=True)
    _draw_branches(ax_zoom, result, oscillating, colours, zoom[0], zoom[1])
    if critical is not None:  # speed marks along the critical branch
        for k in np.linspace(0, len(speeds) - 1, 7).round().astype(int)[1:-1]:
            point = (values[k, critical].real, freq[k, critical])
            ax_zoom.plot(*point, "|", color="0.3", ms=7)
            ax_zoom.annotate(
                f"{speeds[k] * KMH:.0f} km/h",
                point,
                xytext=(0, -11),
                textcoords="offset points",
                fontsize=6.5,
                ha="center",
                color="0.3",
            )
    ax_locus.set_title(
        "root locus (circle: lowest speed, triangle: highest)"
        if result.tracked
        else "root locus (untracked: eigenvalues per speed)"
    )
    ax_zoom.set_title("near the imaginary axis")
    for ax in (ax_locus, ax_zoom):
        ax.axvline(0.0, color="k", lw=0.8)
        ax.set_xlabel("real part (1/s)")
        ax.grid(True, alpha=0.3)
    ax_locus.set_ylabel("damped frequency (Hz)")
    ax_damp.axhline(0.0, color="k", lw=0.8)
    ax_damp.set_ylim(-0.1, 0.6)
    ax_damp.set_xlim(speeds[0], speeds[-1])
    ax_damp.set_xlabel("speed (m/s)")
    ax_damp.set_ylabel("damping ratio -Re/|lambda| (-)")
    ax_damp.grid(True, alpha=0.3)
    top = ax_damp.secondary_xaxis("top", functions=(_to_kmh, _to_ms))
    top.set_xlabel("speed (km/h)")
    if result.critical_speed is not None:
        vc, fc = result.critical_speed, result.critical_frequency_hz
        text = (
            f"V_c = {vc:.2f} m/s ({result.critical_speed_kmh:.1f} km/h)\n"
            f"f = {fc:.2f} Hz, {result.critical_mode}"
        )
        arrow = {"arrowstyle": "-", "color": "r"}
        ax_damp.axvline(vc, color="r", ls="--", lw=1.0)
        ax_damp.plot([vc], [0.0], "*", color="r", ms=13, zorder=5, gid="critical-damping")
        ax_damp.annotate(
            text,
            (vc, 0.0),
            xytext=(10, 45),
            textcoords="offset points",
            fontsize=8,
            color="r",
            arrowprops=arrow,
        )
        for ax in (ax_locus, ax_zoom):
            ax.plot([0.0], [fc], "*", color="r", ms=14, zorder=5, gid="critical-crossing")
        ax_zoom.annotate(
            text,
            (0.0, fc),
            xytext=(-12, 40),
            textcoords="offset points",
            fontsize=8,
            color="r",
            ha="right",
            arrowprops=arrow,
        )
        ax_damp.set_title("damping ratio (critical crossing starred)")
    elif result.indeterminate:
        low, high = result.indeterminate_range
        ax_damp.axvspan(low, speeds[-1] if high is None else high, color="0.85")
        ax_damp.set_title(f"V_c indeterminate (round-off): verdict open from {low:.2f} m/s")
    else:
        ax_damp.set_title(
            "no critical speed in range"
            if not result.unstable_at_start
            else "unstable at the range start"
        )
    _participation_chart(ax_shape, result, colours)
    head = title if title else result.vehicle or "vehicle"
    fig.suptitle(f"lateral stability: {head} ({result.backend})")
    if path is not None:
        fig.savefig(figure_file(path), dpi=110)
    return fig


def _to_kmh(v):
    return v * KMH


def _to_ms(v):
    return v / KMH


def _draw_branches(ax, result, branches, colours, xlim, ylim=None, legend=False) -> None:
    """Branch lines of the locus (real part, Hz), start circle, end triangle, each named once
    at its end where that end is in view (a name is not repeated within 4 % of the view)."""
    values, names = result.eigenvalues, result.branch_names
    freq = values.imag / (2 * np.pi)
    seen = set()
    for j in branches:
        name, colour = names[j], colours[names[j]]
        lw = 2.2 if j == result.critical_branch else 1.1
        ax.plot(
            values[:, j].real,
            freq[:, j],
            "-",
            color=colour,
            lw=lw,
            label=name if legend and name not in seen else None,
            gid=f"branch-{j}",
        )
        seen.add(name)
        ax.plot(values[0, j].real, freq[0, j], "o", color=colour, ms=4, mfc="white")
        ax.plot(values[-1, j].real, freq[-1, j], ">", color=colour, ms=5)
    ax.set_xlim(*xlim)
    if ylim is not None:
        ax.set_ylim(*ylim)
    lo, hi = ax.get_ylim()
    named: list[tuple[str, float, float]] = []
    for j in branches:
        x, y = values[-1, j].real, freq[-1, j]
        near = any(
            n == names[j]
            and abs(x - nx) < 0.04 * (xlim[1] - xlim[0])
            and abs(y - ny) < 0.04 * (hi - lo)
            for n, nx, ny in named
        )
        if xlim[0] <= x <= xlim[1] and lo <= y <= hi and not near:
            named.append((names[j], x, y))
            ax.annotate(
                names[j],
                (x, y),
                xytext=(4, 2),
                textcoords="offset points",
                fontsize=6.5,
                color=colours[names[j]],
            )
    if legend and (branches or not result.tracked):
        ax.legend(fontsize=7, loc="upper left")


def _zoom_limits(result: StabilityResult, xhi: float):
    """View (real part 1/s, frequency Hz) of the zoom panel: the lightly damped low-frequency
    modes, up to twice the critical frequency (or 10 Hz)."""
    fc = result.critical_frequency_hz or 5.0
    return (-12.0, max(xhi, 2.0)), (0.0, 2.0 * fc)


def _locus_limits(values: np.ndarray, oscillating: list[int]) -> tuple[float, float]:
    """Real-part range of the locus view (1/s): the slow, lightly damped modes in view, the
    strongly damped wheelset modes cut at -60 1/s."""
    finite = values.real[:, oscillating] if oscillating else values.real[values.imag > 1e-6]
    if not finite.size:
        return -10.0, 1.0
    return max(np.percentile(finite, 5) * 1.5, -60.0), max(finite.max() * 1.2, 1.0)


def _participation_chart(ax, result: StabilityResult, colours: dict) -> None:
    """Bar chart of :func:`mode_participation` of :func:`shown_mode` (or a note why none)."""
    shown = shown_mode(result)
    if shown is None:
        ax.axis("off")
        ax.text(
            0.5,
            0.5,
            "mode shapes need tracked modes (track_modes=True)",
            ha="center",
            va="center",
            transform=ax.transAxes,
        )
        return
    branch, k = shown
    shares = 100 * mode_participation(result, branch, k)
    pos = np.arange(len(PARTICIPATION_BODIES))
    width = 0.27
    hatches = ("", "//", "..")
    colour = colours.get(result.branch_names[branch], "C0")
    for m, (_, motion) in enumerate(PARTICIPATION_MOTIONS):
        ax.bar(
            pos + (m - 1) * width,
            np.nan_to_num(shares[:, m]),
            width,
            label=motion,
            color=colour,
            alpha=(1.0, 0.65, 0.35)[m],
            hatch=hatches[m],
            edgecolor="k",
            lw=0.5,
            gid=f"participation-{motion}",
        )
    ax.set_xticks(pos, PARTICIPATION_BODIES)
    ax.set_ylabel("kinetic energy share (%)")
    ax.legend(fontsize=8, title="motion", title_fontsize=8)
    ax.grid(True, axis="y", alpha=0.3)
    lam = result.eigenvalues[k, branch]
    which = "critical mode" if branch == result.critical_branch else "least-damped mode"
    where = " (the computed speed nearest V_c)" if branch == result.critical_branch else ""
    ax.set_title(
        f"mode shape of the {which}: {result.branch_names[branch]}, "
        f"{abs(lam.imag) / (2 * np.pi):.2f} Hz, zeta {result.damping_ratios[k, branch]:.3f}, "
        f"at {result.speeds[k]:.1f} m/s ({result.speeds[k] * KMH:.0f} km/h){where}"
    )


def section_names(result) -> list[str]:
    """The ride sections named by position along the car body, front to rear, e.g.
    ``"over bogie 1 (x = +10.4 m)"``, ``"centre (x = +0.0 m)"``: the section whose span holds a
    bogie pivot is *over* it, the one at x = 0 the *centre*, the others *front end*, *rear
    end* or *between* their neighbours (x from the car body centre, positive forward)."""
    x = np.asarray(result.carbody.segment_x, float)
    bogies = list(result.bogie_x)
    over = {result.carbody.segment_of(b): f"over bogie {i + 1}" for i, b in enumerate(bogies)}
    centre = int(np.argmin(np.abs(x)))
    names = []
    for i, xi in enumerate(x):
        if i in over:
            name = over[i]
        elif i == centre and abs(xi) < 0.5 * result.carbody.segment_length:
            name = "centre"
        elif len(bogies) == 2 and xi > bogies[0]:
            name = "front end"
        elif len(bogies) == 2 and xi < bogies[1]:
            name = "rear end"
        elif len(bogies) == 2:
            name = f"between bogie {1 if xi > 0 else 2} and centre"
        else:
            name = f"section {i + 1}"
        names.append(f"{name} (x = {xi:+.1f} m)")
    return names


def weighted_psd(result) -> np.ndarray:
    """Vertical acceleration PSD per section weighted with the A_R weighting W:
    raw PSD x |W(f)|^2, (5, N), (m/s^2)^2/Hz; its integral over the analysis range is the
    square of the weighted RMS."""
    from railmdo.vehiclemodels.comfort import weighting

    return result.acceleration_psd * weighting(result.options.weighting, result.frequencies_hz) ** 2


def ride_figure(result, path: str | Path | None = None, title: str | None = None):
    """Ride result: the weighted car body floor acceleration PSDs (the A_R weighting applied),
    the 1/3-octave band RMS chart (weighted) and the table of modes in the analysis range, the
    sections named by their position. ``title`` names the design shown (the vehicle's name
    without it). Returns the figure; saves it when ``path`` is given."""
    from railmdo.vehiclemodels.comfort import nominal_band_label

    fig = _figure(figsize=(17, 7), layout="constrained")
    ax_psd, ax_band, ax_modes = fig.subplots(1, 3, width_ratios=[1.25, 1.25, 0.8])
    f = result.frequencies_hz
    name = result.options.weighting
    labels = section_names(result)
    rms = result.rms[name]
    psd = weighted_psd(result)
    for i, label in enumerate(labels):
        ax_psd.loglog(f, psd[i], lw=1.0, label=f"{label}: {rms[i]:.3f} m/s^2", gid=f"psd-{i}")
    ax_psd.set_xlabel("frequency (Hz)")
    ax_psd.set_ylabel(f"weighted vertical acceleration PSD, {name} ((m/s^2)^2/Hz)")
    ax_psd.set_xlim(result.options.f_min, result.options.f_max)
    top = psd.max()
    ax_psd.set_ylim(top * 1e-6, top * 3)
    ax_psd.grid(True, which="both", alpha=0.25)
    ax_psd.legend(fontsize=8, loc="upper right", title="section: weighted RMS", title_fontsize=8)
    ax_psd.set_title(f"car body floor acceleration, weighted {name}")
    bands = result.band_rms[name]
    centres = result.band_centres_hz
    width = 0.8 / bands.shape[0]
    pos = np.arange(len(centres))
    for i, label in enumerate(labels):
        ax_band.bar(pos + (i - bands.shape[0] / 2 + 0.5) * width, bands[i], width, label=label)
    ax_band.set_xticks(pos, [nominal_band_label(c) for c in centres], rotation=90, fontsize=7)
    ax_band.set_xlabel("1/3-octave band centre (Hz)")
    ax_band.set_ylabel(f"band RMS, weighted {name} (m/s^2)")
    ax_band.set_title(f"A_R = {result.ride_index:.4f} m/s^2")
    ax_band.grid(True, axis="y", alpha=0.3)
    ax_modes.axis("off")
    rows = [
        [m["name"], f"{m['frequency_hz']:.2f}", f"{100 * m['damping_ratio']:.1f}"]
        for m in result.modes
        if m["frequency_hz"] <= result.options.f_max
    ]
    if rows:
        # the table fills its panel (bbox) with a wide name column: nothing is cut off
        table = ax_modes.table(
            cellText=rows,
            colLabels=["mode", "f (Hz)", "zeta (%)"],
            colWidths=[0.62, 0.19, 0.19],
            cellLoc="left",
            bbox=[0.0, 0.0, 1.0, 1.0],
        )
        table.auto_set_font_size(False)
        table.set_fontsize(7.5)
    ax_modes.set_title(f"modes in the analysis range ({len(rows)})")
    head = title if title else result.vehicle
    fig.suptitle(
        f"vertical ride: {head} ({result.backend}), {result.track}, {result.speed:g} m/s "
        f"({result.speed * KMH:.0f} km/h)"
    )
    if path is not None:
        fig.savefig(Path(path), dpi=110)
    return fig


def wheel_side_labels() -> tuple[str, ...]:
    """Names of the eight wheels on the curve, front to rear: ``"ws1 outer (left)"``, ...
    The curving case is a right-hand curve, so the left rail (+y) is the outer one."""
    return tuple(
        f"ws{w + 1} {side}" for w in range(4) for side in ("outer (left)", "inner (right)")
    )


def track_layout(case, distance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Curvature (1/m) and cant (m) of the track at ``distance`` (m), as the model runs it:
    both rise linearly over the transition; the cant is CANT_BASE sin(theta)."""
    from railmdo.vehiclemodels.track import CANT_BASE

    return np.asarray(case.kappa(distance), float), CANT_BASE * np.sin(case.theta(distance))


def file_stem(name: str) -> str:
    """A design's name as part of a file name: no spaces or path characters
    (``"best w1-1-2"`` -> ``"best_w1-1-2"``)."""
    import re

    return re.sub(r"[^A-Za-z0-9.+-]+", "_", name.strip()).strip("_") or "design"


def curving_figure(result, path: str | Path | None = None, title: str | None = None):
    """Angles of attack (mrad), the eight L/V ratios with the Nadal limit, the wheelsets'
    lateral displacements (mm) with the flangeway clearance, the car body's and bogie frames'
    offsets from the track centre line (mm), and under them the track's curvature and cant,
    against the vehicle centre's distance along the track; transition start and end and
    curve end marked. Wheels are named outer/inner of the right-hand curve. ``title`` names
    the design shown (e.g. ``"nominal"``, ``"best w1-1-2"``; the vehicle's name without it).
    Returns the figure; saves it when ``path`` is given."""
    fig = _figure(figsize=(10, 14), layout="constrained")
    ax_aoa, ax_lv, ax_y, ax_body, ax_track = fig.subplots(
        5, 1, sharex=True, height_ratios=[1, 1.2, 1, 1, 0.7]
    )
    s = result.distance
    c = result.case
    for w in range(4):
        ax_aoa.plot(s, result.angle_of_attack[:, w] * 1e3, label=f"wheelset {w + 1}")
        ax_y.plot(s, result.lateral_displacement[:, w] * 1e3, label=f"wheelset {w + 1}")
    for b, body in enumerate(("car body", "bogie 1", "bogie 2")):
        ax_body.plot(s, result.body_offset[:, b] * 1e3, label=body)
    for k, label in enumerate(wheel_side_labels()):
        ax_lv.plot(
            s, result.lv[:, k], ls="-" if k % 2 == 0 else "--", color=f"C{k // 2}", label=label
        )
    ax_lv.axhline(
        result.nadal_limit, color="k", lw=0.8, ls=":", label=f"Nadal limit {result.nadal_limit:.2f}"
    )
    clearance = result.options.flange_clearance * 1e3
    ax_y.axhline(
        clearance,
        color="r",
        lw=0.9,
        ls="-.",
        gid="flange-clearance-outer",
        label=f"+{clearance:g} mm: outer flange contact",
    )
    ax_y.axhline(
        -clearance,
        color="r",
        lw=0.9,
        ls=":",
        gid="flange-clearance-inner",
        label=f"-{clearance:g} mm: inner flange contact",
    )
    kappa, cant = track_layout(c, s)
    ax_track.plot(s, kappa * 1e3, color="k", label="curvature", gid="curvature")
    ax_cant = ax_track.twinx()
    ax_cant.plot(s, cant * 1e3, color="C1", ls="--", label="cant", gid="cant")
    ax_track.set_ylabel("curvature (1/km)")
    ax_cant.set_ylabel("cant (mm)", color="C1")
    ax_cant.tick_params(axis="y", colors="C1")
    ax_track.set_ylim(-0.05 * c.curvature * 1e3, 1.15 * c.curvature * 1e3)
    ax_cant.set_ylim(-0.05 * c.cant * 1e3, 1.15 * max(c.cant * 1e3, 1e-9))
    ax_track.legend(
        handles=ax_track.get_lines() + ax_cant.get_lines(), fontsize=8, loc="center right"
    )
    for ax in (ax_aoa, ax_lv, ax_y, ax_body, ax_track):
        for x in (c.tangent, c.tangent + c.transition, c.end):
            ax.axvline(x, color="grey", lw=0.8, ls=":")
        ax.grid(True, alpha=0.3)
    ax_aoa.set_ylabel("angle of attack (mrad)")
    ax_lv.set_ylabel("L/V (-)")
    ax_y.set_ylabel("wheelset lateral displacement,\n+ toward the outer rail (mm)")
    ax_body.set_ylabel("body offset from\ncentre line (mm)")
    ax_body.legend(fontsize=8, ncol=3)
    ax_track.set_xlabel(
        "distance of the vehicle centre (m); dotted: transition start/end, curve end"
    )
    ax_aoa.legend(fontsize=8, ncol=4)
    ax_lv.legend(fontsize=7, ncol=3)
    ax_y.legend(fontsize=7, ncol=3)
    head = title if title else result.vehicle
    fig.suptitle(
        f"curving: {head} ({result.backend})\nright-hand curve R {c.radius:g} m, cant "
        f"{c.cant * 1e3:g} mm, {result.speed:g} m/s ({result.speed * KMH:.0f} km/h)"
    )
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig
