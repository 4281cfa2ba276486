"""What every figure of ``python -m cpd_sweep plot`` shares: display units (rpm, kN, kN m,
MPa, m/s), symbols in legends (``Ft = 0.5 kN m``), titles, panel letters (a), (b), markers of
failed or non-finite points, the note on the severity bands, label fitting and saving.

``matplotlib`` is an optional dependency (``pip install -e '.[plot]'``); it is imported only
by :func:`pyplot`, with the non-interactive Agg backend, so the simulation never needs it.
"""
from __future__ import annotations

import re
import string
from pathlib import Path

import numpy as np
import xarray as xr

# Greek names in the parameters' long_names, as a drilling report writes them
GREEK = {"epsilon": "ε", "sigma": "σ", "Omega0": "Ω0", "zeta": "ζ", "L_p": "Lp", "L_c": "Lc"}
# the labels of a ``mode`` axis as a reader says them
MODE_NAMES = {"none": "non-impact drilling", "cpd": "CPD"}
IMPACT_AMPLITUDES = ("axial_impact_amplitude", "torsional_impact_amplitude")
BAND_NOTE = "severity bands: a reconstruction (docs/metrics.md), not the paper's table"
FAILED_LABEL = "failed or non-finite point"
FAILED_STYLE = dict(marker="X", color="#CC0000", ms=9, ls="none", mec="white", mew=0.8)
MARKERS = ("o", "s", "^", "D", "v", "P", "*")
LINESTYLES = ("-", "--", "-.", ":")
# two curves closer than this share of the panel's largest value are said to coincide
COINCIDE = 0.01


def pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def display_units(units: str, values=None) -> tuple[float, str]:
    """``(factor, units)`` to show values stored in ``units``: Pa -> MPa (from 0.1 MPa),
    N -> kN and N m -> kN m always (the paper's units, the same in every figure), m s-1 ->
    m/s, rad s-1 -> rpm; else unchanged."""
    vals = np.asarray([] if values is None else values)
    vals = vals[np.isfinite(vals)] if vals.dtype.kind in "fiu" else np.asarray([])
    big = float(np.max(np.abs(vals))) if vals.size else np.inf  # no values: convert
    if units == "Pa" and big >= 1e5:
        return 1e-6, "MPa"
    if units in ("N", "N m"):
        return 1e-3, "k" + units
    if units == "m s-1":
        return 1.0, "m/s"
    if units == "rad s-1":
        return 30.0 / np.pi, "rpm"
    return 1.0, units


def _long_name(var: xr.DataArray, name: str | None) -> str:
    """The long_name without a trailing ``(units)`` (``Omega0 (rpm)``)."""
    text = str(var.attrs.get("long_name", name or var.name))
    units = str(var.attrs.get("units", ""))
    if units:
        text = re.sub(rf"\s*[\(\[]{re.escape(units)}[\)\]]$", "", text)
    return text


def label(var: xr.DataArray, name: str | None = None, units: str | None = None) -> str:
    """``long_name [units]`` of a variable or coordinate (name if it has no long_name; a unit
    the long_name already ends with is not repeated; a Greek symbol at its end as the letter);
    ``units`` overrides the stored units
    (after a conversion)."""
    words = _long_name(var, name).split(" ")
    text = " ".join(words[:-1] + [GREEK.get(words[-1], words[-1])])
    units = var.attrs.get("units", "") if units is None else units
    return f"{text} [{units}]" if units not in ("", "1") else text


def symbol(ds: xr.Dataset, name: str) -> str:
    """The symbol of a coordinate (``Fa``, ``Ft``, ``f``, ``ε``, ``Ω0``): the last word of its
    long_name when that is a symbol, else the name with spaces."""
    last = _long_name(ds[name], name).split()[-1]
    if last in GREEK:
        return GREEK[last]
    if re.fullmatch(r"[A-Za-z][A-Za-z]?[0-9a-z_]{0,2}", last) and last != name \
            and (len(last) <= 2 or last[0].isupper()):
        return last
    return name.replace("_", " ")


def value_text(ds: xr.Dataset, name: str, value) -> str:
    """``value units`` in display units (``0.5 kN m``)."""
    coord = ds[name]
    if np.asarray(value).dtype.kind not in "fiu":
        return str(value)
    factor, units = display_units(coord.attrs.get("units", ""), coord.values)
    units = "" if units == "1" else units
    return f"{float(value) * factor:.4g} {units}".strip()


def point_tag(ds: xr.Dataset, dim: str, value) -> str:
    """A point of an axis as a report writes it: ``Ft = 0.5 kN m`` for a number; for a label
    (``mode = cpd``) its reader's name with the parameters zipped along it, ``CPD (Fa = 5 kN,
    Ft = 1 kN m, f = 20 Hz)``, and no parameters where the impact amplitudes are all zero."""
    coord = ds[dim]
    if coord.dtype.kind in "fiu":
        return f"{symbol(ds, dim)} = {value_text(ds, dim, value)}"
    i = list(coord.values).index(value)
    zipped = [n for n, c in ds.coords.items() if n != dim and c.dims == (dim,)]
    parts = [f"{symbol(ds, n)} = {value_text(ds, n, ds[n].values[i])}" for n in zipped]
    amps = [float(ds[n].values[i]) for n in zipped if n in IMPACT_AMPLITUDES]
    name = MODE_NAMES.get(str(value), str(value)) if dim == "mode" else f"{dim} = {value}"
    if not parts or (amps and not any(amps)):
        return name
    return f"{name} ({', '.join(parts)})"


def figure_title(ds: xr.Dataset) -> str:
    """The file's title without a repeated name (``fig14: Fig. 14: ...`` -> ``Fig. 14: ...``)."""
    title = str(ds.attrs.get("title", ""))
    name, sep, rest = title.partition(": ")
    if sep and re.match(r"(?i)fig(ure|s)?\.?\s*\d", rest) and re.match(r"(?i)fig", name):
        return rest
    return title


def letter_panels(axes) -> None:
    """Panel letters (a), (b), ... in the order given, at the left of each panel's title."""
    for i, ax in enumerate(axes):
        letter = "(" + string.ascii_lowercase[i % 26] + "'" * (i // 26) + ")"
        old = ax.get_title(loc="left")
        ax.set_title(f"{letter} {old}".strip(), loc="left", fontsize="medium")


def mark_failed(ax, x, y, ok=None, label: str | None = FAILED_LABEL, first: bool = False) -> int:
    """Mark the points whose ``y`` is not finite (or ``ok`` is False) with a red X on the
    panel's bottom edge at their ``x`` (``first``: only the first, for a trace); returns how
    many were marked."""
    x, y = np.asarray(x), np.asarray(y, dtype=float)
    bad = ~np.isfinite(y) if ok is None else ~np.isfinite(y) | ~np.asarray(ok, dtype=bool)
    if not bad.any():
        return 0
    if first:
        bad = np.arange(bad.size) == int(np.argmax(bad))
    ax.plot(x[bad], np.zeros(int(bad.sum())), transform=ax.get_xaxis_transform(),
            clip_on=False, zorder=5, label=label, **FAILED_STYLE)
    return int(bad.sum())


def coincide(a, b, scale: float) -> bool:
    """True if two curves lie within :data:`COINCIDE` x ``scale`` of each other everywhere."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    both = np.isfinite(a) & np.isfinite(b)
    if not both.any() or scale <= 0:
        return False
    return bool(np.max(np.abs(a[both] - b[both])) <= COINCIDE * scale)


def coinciding_pairs(curves: dict, scale: float) -> list[tuple[str, str]]:
    """The pairs of ``{label: values}`` that coincide (:func:`coincide`)."""
    names = list(curves)
    return [(p, q) for i, p in enumerate(names) for q in names[i + 1:]
            if coincide(curves[p], curves[q], scale)]


def coincide_note(ax, curves: dict, scale: float) -> str:
    """Write on ``ax`` (bottom right, outside the layout) which of the labelled ``curves``
    coincide (:func:`coinciding_pairs`): ``all curves coincide`` or one line per group of
    coinciding curves; returns the text ("" if none do)."""
    groups: list[set] = []
    for p, q in coinciding_pairs(curves, scale):
        hit = [g for g in groups if p in g or q in g]
        merged = set().union({p, q}, *hit)
        groups = [g for g in groups if g not in hit] + [merged]
    if not groups:
        return ""
    if len(groups) == 1 and len(groups[0]) == len(curves):
        text = "all curves coincide" if len(curves) > 2 else "curves coincide"
    else:
        text = "\n".join("coincide: " + ", ".join(c for c in curves if c in g) for g in groups)
    ax.text(0.98, 0.03, text, transform=ax.transAxes, ha="right", va="bottom",
            fontsize="x-small", in_layout=False, zorder=6,
            bbox=dict(fc="white", ec="none", alpha=0.8, pad=1))
    return text


def fit_labels(fig, smallest: float = 7.0) -> None:
    """Shrink axis labels longer than their axis (and a suptitle wider than the figure) down
    to ``smallest`` points, keeping each on one line. Measured against the axes' positions
    before the layout engine runs (no drawing: a figure of 20 panels draws in about 1 s)."""
    renderer = fig.canvas.get_renderer()
    page = fig.bbox
    texts = []
    for ax in fig.axes:
        box = ax.get_position()
        texts += [(ax.yaxis.label, box.height * page.height, "height"),
                  (ax.xaxis.label, box.width * page.width, "width")]
    if fig._suptitle is not None:
        texts.append((fig._suptitle, page.width * 0.95, "width"))
    for text, room, side in texts:
        while text.get_text() and getattr(text.get_window_extent(renderer), side) > room \
                and text.get_fontsize() > smallest:
            text.set_fontsize(text.get_fontsize() - 0.5)


def output_path(path: Path, out: str | Path | None) -> Path:
    """The figure path: ``out`` itself if it names a file (its suffix picks the format), else
    ``out/<result stem>.png`` for a directory (an existing one, or a path without a suffix,
    created); default: the result file with ``.png``."""
    if out is None:
        return path.with_suffix(".png")
    out = Path(out)
    if out.is_dir() or (not out.exists() and out.suffix == ""):
        return out / f"{path.stem}.png"
    return out


def save(fig, out: Path, dpi: int = 120) -> Path:
    """Write ``fig`` to ``out`` (its folder created) and close it; returns ``out``. The
    layout is computed once and frozen first: ``savefig`` would otherwise draw the figure
    twice, once for the layout alone (a third of the draw time of a 20-panel trace figure)."""
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        engine = fig.get_layout_engine()
        if engine is not None:
            fig.set_dpi(dpi)
            engine.execute(fig)
            fig.set_layout_engine("none")
        fig.savefig(out, dpi=dpi)
    finally:
        pyplot().close(fig)
    return out
