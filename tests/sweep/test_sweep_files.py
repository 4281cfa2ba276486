"""Sweep files: syntax, validation errors naming the key path, and the shipped figure sweeps."""
import math
from pathlib import Path

import numpy as np
import pytest

from cpd_sweep import cli
from cpd_sweep.model.params import RPM
from cpd_sweep.sweep.sweepfile import load_sweep, parse_sweep

ROOT = Path(__file__).resolve().parents[2]

# A tiny sweep: 11-node string (200 m elements), 0.3 s simulated at dt 2e-4.
TINY = """
[sweep]
name = "tiny"
description = "tiny sweep for the tests"
preset = "hard"
[params]
element_length = 200.0
initial_bit_rotary_speed_perturbation = 0.5
[axes]
axial_impact_amplitude = [5e3, 0.0]
[axes.mode]
labels = ["none", "cpd"]
torsional_impact_amplitude = [0.0, 1000.0]
impact_frequency = [20.0, 30.0]
[solver]
dt = 2e-4
t_end = 0.3
t_transient = 0.1
[output]
traces = ["bit_rotary_speed", "weight_on_bit"]
stride = 25
reference = {mode = "none"}
[compute]
scheduler = "synchronous"
"""


def edit(text, old, new):
    assert old in text, old
    return text.replace(old, new)


def test_axes_expand_to_the_product_with_zipped_groups_and_sorted_numbers():
    s = parse_sweep(TINY)
    g = s.grid
    assert g.dims == ("axial_impact_amplitude", "mode") and g.shape == (2, 2)
    assert g.axes[0].values == (0.0, 5000.0)          # sorted ascending
    assert g.axes[1].values == ("none", "cpd")        # labels keep the file's order
    assert g.overrides(3) == {"element_length": 200.0,
                              "initial_bit_rotary_speed_perturbation": 0.5,
                              "axial_impact_amplitude": 5000.0,
                              "torsional_impact_amplitude": 1000.0, "impact_frequency": 30.0}
    assert g.overrides(0)["torsional_impact_amplitude"] == 0.0
    assert s.output.kernel_output.stride == 25 and s.output.reference == {"mode": "none"}
    assert len(s.sha256) == 64 and s.text == TINY


def test_ranges_ties_rpm_strings_and_integers():
    s = parse_sweep(edit(TINY, "[axes.mode]", """
[axes.intrinsic_specific_energy]
start = 140e6
stop = 100e6
num = 3
tie = {contact_stress = "intrinsic_specific_energy", wear_flat_length = 1e-11}
[axes.rotary_speed_rpm]
values = [120.0, 60.0]
[axes.impact_waveform]
values = ["sine", "half_sine"]
[axes.blade_count]
values = [5, 4]
[axes.mode]"""))
    by = {a.name: a for a in s.grid.axes}
    eps = by["intrinsic_specific_energy"]
    assert eps.values == (100e6, 120e6, 140e6)
    assert eps.sets["contact_stress"] == eps.values
    assert eps.sets["wear_flat_length"] == pytest.approx((1e-3, 1.2e-3, 1.4e-3))
    assert by["rotary_speed_rpm"].values == (60.0, 120.0) and by["rotary_speed_rpm"].units == "rpm"
    assert by["impact_waveform"].values == ("sine", "half_sine")
    assert by["blade_count"].values == (4, 5) and isinstance(by["blade_count"].values[0], int)
    assert s.grid.size == 2 * 3 * 2 * 2 * 2 * 2
    from cpd_sweep.config import merged_params
    p = merged_params(s.preset, s.grid.overrides(0))
    assert p.rotary_speed == pytest.approx(60 * RPM) and p.contact_stress == 100e6


@pytest.mark.parametrize("old, new, words", [
    ("axial_impact_amplitude = [5e3, 0.0]", "axial_impact_amplitud = [5e3, 0.0]",
     ["axes.axial_impact_amplitud: unknown parameter", "did you mean 'axial_impact_amplitude'"]),
    ("stride = 25", "strid = 25", ["output.strid: unknown key", "did you mean 'stride'"]),
    ("element_length = 200.0", "element_lenght = 200.0",
     ["params.element_lenght", "did you mean 'element_length'"]),
    ("impact_frequency = [20.0, 30.0]", "impact_frequncy = [20.0, 30.0]",
     ["axes.mode.impact_frequncy: unknown key", "did you mean 'impact_frequency'"]),
    ("[compute]", "[computer]", ["computer: unknown key", "did you mean 'compute'"]),
    ("preset = \"hard\"", "preset = \"hrad\"", ["sweep.preset = 'hrad'", "did you mean 'hard'"]),
    ("axial_impact_amplitude = [5e3, 0.0]", "axial_impact_amplitude = []",
     ["axes.axial_impact_amplitude: empty axis"]),
    ("labels = [\"none\", \"cpd\"]", "labels = []", ["axes.mode.labels: empty axis"]),
    ("axial_impact_amplitude = [5e3, 0.0]", "pipe_length = [800.0, 25000.0]",
     ["axes.pipe_length[1] = 25000.0: out of range", "(0, 20000] m"]),
    ("axial_impact_amplitude = [5e3, 0.0]", "blade_count = [5, 60]",
     ["axes.blade_count[1] = 60: out of range", "[1, 50]"]),
    ("impact_frequency = [20.0, 30.0]", "impact_frequency = [20.0, -30.0]",
     ["axes.mode.impact_frequency[1] = -30.0: out of range", "(0, 10000] Hz"]),
    ("axial_impact_amplitude = [5e3, 0.0]", "pipe_inner_diameter = [0.1, 0.2]",
     ["axes.pipe_inner_diameter = 0.2: must be smaller than pipe_outer_diameter",
      "at grid point pipe_inner_diameter = 0.2, mode = 'none'"]),
    ("axial_impact_amplitude = [5e3, 0.0]", "impact_waveform = ['sine', 'square']",
     ["axes.impact_waveform[1] = 'square'", "'half_sine'"]),
    ("impact_frequency = [20.0, 30.0]", "impact_frequency = [20.0]",
     ["axes.mode.impact_frequency: has 1 values, the axis has 2"]),
    ("axial_impact_amplitude = [5e3, 0.0]", "axial_impact_amplitude = [5e3, 5e3]",
     ["axes.axial_impact_amplitude: repeated value"]),
    ("element_length = 200.0", "element_length = 200.0\nimpact_frequency = 20.0",
     ["axes.mode.impact_frequency: impact_frequency is already set by params.impact_frequency"]),
    ("reference = {mode = \"none\"}", "reference = {mode = \"off\"}",
     ["output.reference.mode = 'off': not a value of the axis"]),
    ("traces = [\"bit_rotary_speed\", \"weight_on_bit\"]", "traces = [\"bit_speed\"]",
     ["output.traces: unknown name 'bit_speed'", "did you mean 'bit_rotary_speed'"]),
    ("dt = 2e-4", "dt = \"auto\"", ["output.traces: needs a fixed solver.dt"]),
    ("t_end = 0.3", "t_end = 0.05", ["solver.t_transient = 0.1"]),
    ("scheduler = \"synchronous\"", "scheduler = \"gpu\"", ["compute.scheduler = 'gpu'"]),
    ("[axes.mode]", "[axes.status]", ["axes.status: a label axis needs a plain name"]),
    ("name = \"tiny\"", "name = \"a/b\"", ["sweep.name = 'a/b'"]),
    ("[sweep]", "[case]\n[sweep]", ["a file is either a case"]),
])
def test_bad_sweep_files_name_the_key_path(old, new, words):
    with pytest.raises(ValueError) as err:
        parse_sweep(edit(TINY, old, new))
    for w in words:
        assert w in str(err.value)


def test_bad_sweep_file_on_the_command_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(edit(TINY, "axial_impact_amplitude = [5e3, 0.0]",
                        "pipe_length = [800.0, 25000.0]"))
    assert cli.main([str(bad)]) == 2
    err = capsys.readouterr().err
    assert "axes.pipe_length[1] = 25000.0: out of range" in err
    assert not (tmp_path / "results").exists()  # nothing ran


def test_dry_run_prints_size_cost_and_runs_nothing(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    f = tmp_path / "tiny.toml"
    f.write_text(edit(TINY, "axial_impact_amplitude = [5e3, 0.0]",
                      "bit_mass = [100.0, 0.01]"))   # the light bit: dt above its limit
    assert cli.main([str(f), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "grid: 4 points = bit_mass 2 x mode 2" in out
    # the 2 points that can run: 1500 steps each of 44 states (11 nodes); failing ones cost 0
    assert "cost: 3000 steps" in out and f"{2 * 1500 * 44:.4g} state-steps" in out
    assert "2 traces x 61 samples" in out
    assert "will fail: bit_mass = 0.01, mode = 'none': solver.dt" in out
    assert not (tmp_path / "results").exists()



def test_dry_run_takes_a_chunk_size_from_the_command_line(tmp_path, capsys, monkeypatch):
    # the checked --chunk-size (an int), not its text: "4" crashed the memory estimate
    monkeypatch.chdir(tmp_path)
    f = tmp_path / "tiny.toml"
    f.write_text(TINY)
    assert cli.main([str(f), "--dry-run", "--chunk-size", "3"]) == 0
    assert "grid: 4 points" in capsys.readouterr().out

# The paper's values (Sec. 3, 4.1, 4.2); CPD = Fa 5 kN, Ft 1000 N m, 20 Hz.
MODE = {"axial_impact_amplitude": (0.0, 5e3), "torsional_impact_amplitude": (0.0, 1000.0),
        "impact_frequency": (20.0, 20.0)}
SHIPPED = {
    "fig05": ("paper", {"rotary_speed_rpm": (120.0,)}),
    "fig07_08": ("paper", {"mode": ("none", "cpd")}),
    "fig09_10": ("paper", {"mode": ("none", "cpd")}),
    "fig11": ("paper", {"axial_impact_amplitude": (0.0, 2.5e3, 5e3, 7.5e3, 10e3),
                       "torsional_impact_amplitude": (0.0, 500.0, 1000.0)}),
    "fig11_continuation": ("paper", {"axial_impact_amplitude": (0.0, 2.5e3, 5e3, 7.5e3, 10e3),
                                     "direction": ("up", "down")}),
    "fig12": ("paper", {"torsional_impact_amplitude": (0.0, 250.0, 500.0, 750.0, 1000.0),
                       "axial_impact_amplitude": (0.0, 5e3, 10e3)}),
    "fig13": ("paper", {"impact_frequency": (10.0, 20.0, 30.0, 40.0, 50.0)}),
    "fig14": ("paper", {"intrinsic_specific_energy": (100e6, 110e6, 120e6, 130e6, 140e6),
                       "mode": ("none", "cpd")}),
    "fig15": ("paper", {"pipe_length": (800.0, 1300.0, 1800.0, 2300.0, 2800.0),
                       "mode": ("none", "cpd")}),
}


def test_every_figure_has_a_sweep_file():
    assert sorted(p.stem for p in (ROOT / "sweeps").glob("fig*.toml")) == sorted(SHIPPED)


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_shipped_sweep_matches_the_paper(name, capsys):
    path = ROOT / "sweeps" / f"{name}.toml"
    s = load_sweep(path)
    preset, axes = SHIPPED[name]
    assert s.name == name and s.preset == preset
    assert {a.name: a.values for a in s.grid.axes} == axes
    # a 30 s window as in the paper: on the grown state of the steady start (200-500 s), or
    # for fig05 (from rest) after the start-up
    # a continuation point runs 300 s from the end of the one before (docs/sweeps.md)
    t_end = {"fig05": 180.0, "fig11_continuation": 300.0}.get(name, 600.0)
    assert (s.solver.dt, s.solver.t_end, s.solver.t_transient) == (1e-4, t_end, t_end - 30.0)
    from cpd_sweep.config import merged_params
    for i in range(s.grid.size):
        p = merged_params(s.preset, s.grid.overrides(i))
        c = s.grid.coords(i)
        assert p.initial_bit_rotary_speed_perturbation == 0.5
        if "mode" in c:
            k = ("none", "cpd").index(c["mode"])
            assert all(getattr(p, key) == v[k] for key, v in MODE.items())
            assert s.output.reference == {"mode": "none"}
        if name == "fig13":
            assert (p.axial_impact_amplitude, p.torsional_impact_amplitude) == (5e3, 1000.0)
        if name in ("fig11", "fig12", "fig11_continuation"):
            assert p.impact_frequency == 20.0
        if name == "fig11_continuation":  # from rest, stick-slip first, then the tool
            assert (p.initial_state, p.torsional_impact_amplitude) == ("rest", 1000.0)
            assert (p.impact_start_time, p.impact_ramp_time) == (60.0, 1.0)
            assert s.continuation.axis == "axial_impact_amplitude"
        if name == "fig14":
            assert p.contact_stress == p.intrinsic_specific_energy
        else:  # Sec. 4.1.1 soft rock, else the Sec. 4.1.2 hard rock
            rock = 50e6 if name == "fig07_08" else 120e6
            assert p.contact_stress == p.intrinsic_specific_energy == rock
        if name == "fig15":
            assert p.collar_length == 200.0 and p.element_length == 25.0
        if name == "fig05":
            assert p.rotary_speed == pytest.approx(120 * RPM)
            assert p.axial_impact_amplitude == p.torsional_impact_amplitude == 0.0
    assert bool(s.output.traces) == (name in ("fig05", "fig07_08", "fig09_10"))
    assert cli.main([str(path), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert f"grid: {s.grid.size} points" in out and "will fail" not in out
    if name == "fig15":  # pipe length changes the number of 25 m elements
        assert "nodes 41-121" in out
    n_steps = math.ceil(t_end / 1e-4 - 1e-9)
    assert f"cost: {n_steps * s.grid.size:.4g} steps" in out
    assert np.prod([len(v) for v in axes.values()]) == s.grid.size
