"""Regime-map and switch-on figures (study/regime_plots.py) on synthetic Datasets: categorical
colours per regime, hatching exactly where the starts disagree, the counts and cure times
written in the cells, t_on marked, every text inside the figure, and the plot command's
dispatch (regime files here, every other file to study/plots.py)."""
import numpy as np
import pytest
import xarray as xr

pytest.importorskip("matplotlib")
from matplotlib.colors import to_hex  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from cpd_sweep.study import regime_plots as rp  # noqa: E402
from cpd_sweep.study.regime import NO_STICK, STICK_SLIP  # noqa: E402

FA, FT = rp.FA, rp.FT
AMP = {FA: ("N", "axial impact load amplitude Fa"),
       FT: ("N m", "torsional impact load amplitude Ft")}


def _coords(fa, ft):
    return {FA: (FA, fa, {"units": AMP[FA][0], "long_name": AMP[FA][1]}),
            FT: (FT, ft, {"units": AMP[FT][0], "long_name": AMP[FT][1]})}


def ensemble():
    """Fa(3) x Ft(2) x start(3); the starts disagree at (5 kN, 0) and (10 kN, 1 kN m)."""
    sf = np.zeros((3, 2, 3))
    sf[0] = 0.2                      # no impact: every start sticks
    sf[1, 0, 2] = 0.1                # 5 kN, 0: only the third start sticks
    sf[2, 1, 1:] = 0.05              # 10 kN, 1 kN m: two of three stick
    coords = dict(_coords([0.0, 5e3, 1e4], [0.0, 1e3]), start=["a", "b", "c"],
                  initial_state=("start", ["steady", "rest", "file"]))
    dims = (FA, FT, "start")
    return xr.Dataset({"stick_fraction": (dims, sf), "S1": (dims, 0.05 + 5 * sf,
                                                           {"window": "t >= 570.0 s"}),
                       "status": (dims, np.zeros(sf.shape, np.int8))},
                      coords=coords, attrs={"title": "regime_map"})


SWEEP_TOML = """[params]
impact_start_time = 40.0
impact_ramp_time = 2.0
[solver]
t_end = 100.0
"""


def switch_on():
    """Fa(2) x Ft(2), bit speed traces over 0-100 s, CPD on at 40 s: the Fa 10 kN, Ft 1 kN m
    point stops sticking 12.3 s after t_on, the others stick to the end."""
    t = np.round(np.arange(0, 100.001, 0.01), 2)
    base = 12.57 * (1 + np.sin(2 * np.pi * 0.25 * t))
    base = np.where(np.sin(2 * np.pi * 0.25 * t) < -0.9, 0.0, base)
    cured = np.where(t <= 52.3, base, 12.57)
    cured[np.isclose(t, 52.3)] = 0.0
    speed = np.broadcast_to(base, (2, 2, t.size)).copy()
    speed[1, 1] = cured
    sf = np.array([[0.2, 0.2], [0.2, 0.0]])
    dims = (FA, FT)
    return xr.Dataset({"bit_rotary_speed": (dims + ("time",), speed, {"units": "rad s-1"}),
                       "stick_fraction": (dims, sf), "S1": (dims, 0.06 + 5 * sf,
                                                            {"window": "t >= 70.0 s"}),
                       "Sa": (dims, np.full((2, 2), 0.3)),
                       "bounce_fraction": (dims, np.full((2, 2), 0.05)),
                       "bit_speed_mean_rpm": (dims, np.full((2, 2), 120.0))},
                      coords=dict(_coords([0.0, 1e4], [0.0, 1e3]), time=t),
                      attrs={"title": "cure_map", "sweep_toml": SWEEP_TOML})


def cells(ax, hatched=False):
    """{(i, j): rectangle} of the map's cells (``hatched``: of the stripes over them), keyed
    by the cell centre."""
    return {(round(p.get_x() + 0.5), round(p.get_y() + 0.5)): p for p in ax.patches
            if isinstance(p, Rectangle) and bool(p.get_hatch()) == hatched}


def texts(ax):
    return {(round(t.get_position()[0]), round(t.get_position()[1])): t.get_text()
            for t in ax.texts}


def assert_inside(fig):
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    page = fig.bbox
    every = [t for ax in fig.axes for t in (ax.xaxis.label, ax.yaxis.label, ax.title)
             if t.get_text()] + ([fig._suptitle] if fig._suptitle else [])
    every += [t for leg in fig.legends for t in leg.get_texts()]
    for text in every:
        box = text.get_window_extent(r)
        assert page.x0 - 1 <= box.x0 and box.x1 <= page.x1 + 1, text.get_text()
        assert page.y0 - 1 <= box.y0 and box.y1 <= page.y1 + 1, text.get_text()


def test_regime_map_hatches_where_starts_disagree_and_counts_the_stuck_starts():
    ds = ensemble()
    assert rp.start_dim(ds) == "start"
    fig = rp.plot_regime_map(ds)
    ax = fig.axes[0]
    boxes = cells(ax)
    assert len(boxes) == 6
    stripes = cells(ax, hatched=True)
    assert set(stripes) == {(1, 0), (2, 1)}
    stick, free = rp.REGIME_COLOURS[STICK_SLIP], rp.REGIME_COLOURS[NO_STICK]
    colour = {k: to_hex(p.get_facecolor()).upper() for k, p in boxes.items()}
    assert colour[(0, 0)] == colour[(0, 1)] == colour[(2, 1)] == stick.upper()  # 2 of 3 stick
    assert colour[(1, 0)] == colour[(1, 1)] == colour[(2, 0)] == free.upper()
    # the stripes take the colour of the starts that disagree with the cell's colour
    assert to_hex(stripes[(1, 0)].get_edgecolor()).upper() == stick.upper()
    assert to_hex(stripes[(2, 1)].get_edgecolor()).upper() == free.upper()
    words = texts(ax)
    assert words[(0, 0)] == "3/3 starts stick" and words[(1, 0)] == "1/3 starts stick:\nc"
    assert words[(2, 1)] == "2/3 starts stick:\nb\nc" and words[(2, 0)] == "0/3 starts stick"
    assert [t.get_text() for t in ax.get_xticklabels()] == ["0", "5", "10"]  # kN
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert legend == [NO_STICK, STICK_SLIP, "starts disagree (stripes: the other regime)"]
    assert "window 570" not in ax.get_title()  # no t_end in this synthetic file: as stored
    assert_inside(fig)


def test_cure_map_cells_give_S1_and_the_cure_time():
    ds = switch_on()
    assert rp.switch_on_time(ds) == 40.0 and rp.start_dim(ds) is None
    fig = rp.plot_regime_map(ds)
    words = texts(fig.axes[0])
    assert words[(1, 1)] == "S1 0.06\nstuck 0 %\nlast stick\nt_on+12 s"
    assert words[(0, 0)].endswith("still sticks") and words[(0, 0)].startswith("S1 1.06")
    assert not cells(fig.axes[0], hatched=True)
    assert "window 70-100 s" in fig.axes[0].get_title()
    assert_inside(fig)


def test_switch_on_marks_t_on_and_states_each_point_fate():
    ds = switch_on()
    fig = rp.plot_switch_on(ds)
    rows = [ax for ax in fig.axes if ax.get_ylabel()]
    assert len(rows) == 2  # no impact, then the largest Fa at the largest Ft
    assert rows[0].get_title(loc="left").endswith("still sticks at the end")
    assert rows[1].get_title(loc="left") == ("(c) Fa = 10 kN, Ft = 1 kN m: last stick at "
                                             "t_on + 12.3 s")  # panels (a)-(d), symbols
    for ax in rows:
        lines = [ln for ln in ax.lines if np.allclose(ln.get_xdata(), 40.0)]
        assert lines, "t_on is not marked"
        x = ax.lines[0].get_xdata()
        assert x.min() <= 20.0 + 1e-9 and x.max() >= 80.0 - 1e-9   # 20 s before, 40 s after
        assert np.nanmax(ax.lines[0].get_ydata()) == pytest.approx(2 * 12.57 * 30 / np.pi, 1e-3)
    window = [ax for ax in fig.axes if "S1" in ax.get_title(loc="left")]
    assert len(window) == 2 and window[1].lines[0].get_xdata().min() >= 70.0
    assert_inside(fig)
    with pytest.raises(ValueError, match="impact_start_time"):
        rp.plot_switch_on(ds.assign_attrs(sweep_toml="[params]\n"))


def test_plot_any_sends_regime_files_here_and_the_others_on(tmp_path):
    ds = switch_on()
    ds.to_netcdf(tmp_path / "cure.nc")
    out = rp.plot_any(tmp_path / "cure.nc", tmp_path / "figs")
    assert [p.name for p in out] == ["cure.png", "cure_cost.png", "cure_switch_on.png"]
    assert all(p.stat().st_size > 1000 for p in out)
    ensemble().to_netcdf(tmp_path / "map.nc")
    assert [p.name for p in rp.plot_any(tmp_path / "map.nc")] == ["map.png"]
    plain = switch_on().drop_vars("bit_rotary_speed").assign_attrs(sweep_toml="[params]\n")
    plain.attrs["title"] = "fig11"
    plain.to_netcdf(tmp_path / "fig11.nc")
    assert not rp.is_regime_file(plain)
    assert [p.name for p in rp.plot_any(tmp_path / "fig11.nc")] == ["fig11.png"]


def test_cost_panels_write_each_cell_value():
    fig = rp.plot_cost(switch_on())
    titles = [ax.get_title() for ax in fig.axes]
    assert titles == ["Sa, RMS bit axial acceleration [g]", "bit off bottom [% of time]",
                      "bit stuck [% of time]"]
    assert sorted(t.get_text() for t in fig.axes[1].texts) == ["5"] * 4
    assert sorted(t.get_text() for t in fig.axes[2].texts) == ["0", "20", "20", "20"]
    assert_inside(fig)


def test_the_plot_command_writes_the_switch_on_figures(tmp_path, capsys):
    from cpd_sweep.cli import main
    switch_on().to_netcdf(tmp_path / "cure.nc")
    assert main(["plot", str(tmp_path / "cure.nc"), "-o", str(tmp_path / "figs/")]) == 0
    names = ("cure.png", "cure_cost.png", "cure_switch_on.png")
    assert capsys.readouterr().err.strip() == "-> " + ", ".join(
        str(tmp_path / "figs" / n) for n in names)
    assert all((tmp_path / "figs" / n).read_bytes()[:4] == b"\x89PNG" for n in names)


def test_three_regimes_from_the_regime_summary_get_three_colours():
    from cpd_sweep.model.regime import regime_attrs
    ds = ensemble()
    flags = np.zeros(ds["stick_fraction"].shape, dtype=np.int8)  # steady
    flags[0] = 1                     # no impact: torsional oscillation from every start ...
    flags[0, :, 2] = 2               # ... but stick-slip from the third
    ds["regime"] = (ds["stick_fraction"].dims, flags, regime_attrs("regime"))
    fig = rp.plot_regime_map(ds)
    colour = {k: to_hex(p.get_facecolor()).upper() for k, p in cells(fig.axes[0]).items()}
    stripes = cells(fig.axes[0], hatched=True)
    osc = rp.REGIME_COLOURS["torsional oscillation"].upper()
    assert colour[(0, 0)] == colour[(0, 1)] == osc
    assert colour[(1, 0)] == rp.REGIME_COLOURS["steady"].upper()
    assert set(stripes) == {(0, 0), (0, 1)}
    assert to_hex(stripes[(0, 0)].get_edgecolor()).upper() == rp.REGIME_COLOURS[STICK_SLIP]
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert legend[:3] == ["steady", "torsional oscillation", STICK_SLIP]


def test_a_record_that_ends_before_t_on_gives_the_map_without_cure_times(tmp_path):
    ds = switch_on().sel(time=slice(0.0, 30.0))
    ds.to_netcdf(tmp_path / "short.nc")
    out = rp.plot_any(tmp_path / "short.nc")
    assert [p.name for p in out] == ["short.png", "short_cost.png"]
    words = texts(rp.plot_regime_map(ds).axes[0])
    assert words[(0, 0)] == "S1 1.06\nstuck 20 %"


def test_a_failed_cell_is_said_to_have_failed():
    ds = switch_on()
    ds["status"] = ((FA, FT), np.array([[0, 0], [0, 2]], dtype=np.int8))
    for name in ("S1", "Sa", "stick_fraction", "bounce_fraction"):
        ds[name][1, 1] = np.nan
    fig = rp.plot_regime_map(ds)
    assert texts(fig.axes[0])[(1, 1)] == "failed or\nnon-finite"
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert rp.UNKNOWN_LABEL in legend
    cost = rp.plot_cost(ds)
    assert [ax.get_title(loc="left") for ax in cost.axes] == ["(a)", "(b)", "(c)"]
    assert all(texts(ax)[(1, 1)] == "failed" for ax in cost.axes)
