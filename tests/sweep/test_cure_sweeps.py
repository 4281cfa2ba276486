"""The shipped switch-on studies (issue 11, item 5): sweeps/cure_stickslip_state.toml (the
developed stick-slip), sweeps/cure_map.toml, cure_map_strong.toml and cure_map_wearflat5.toml
(CPD switched on into it) and sweeps/regime_map.toml (five starts per point) parse, set what
docs/validation.md says they set, and dry-run without a point that will fail."""
import cmath
import math
import re
from pathlib import Path

import pytest

from cpd_sweep import cli
from cpd_sweep.config import load_case, merged_params, parse_case
from cpd_sweep.run import run_case
from cpd_sweep.sweep.sweepfile import load_sweep, parse_sweep

ROOT = Path(__file__).resolve().parents[2]
SWEEPS = ROOT / "sweeps"
FIG11_FA = (0.0, 2.5e3, 5e3, 7.5e3, 10e3)
FIG11_FT = (0.0, 500.0, 1000.0)
FA, FT = "axial_impact_amplitude", "torsional_impact_amplitude"


def ramp_gain(k: float) -> float:
    """|G(k)| of docs/model.md: the share of a switched-on sine's impulse a quintic ramp
    over k radians leaves (closed form, independent of the kernel)."""
    e = cmath.exp(1j * k)
    return abs(60j * (e - 1) / k**3 - 360 * (e + 1) / k**4 - 720j * (e - 1) / k**5)


def check_hard_rock(p):
    assert p.intrinsic_specific_energy == p.contact_stress == 120e6  # Sec. 4.1.2


def test_the_stickslip_state_starts_from_rest_without_impact():
    case = load_case(SWEEPS / "cure_stickslip_state.toml")
    p = case.params
    check_hard_rock(p)
    assert p.initial_state == "rest" and p.initial_bit_rotary_speed_perturbation == 0.0
    assert p.axial_impact_amplitude == p.torsional_impact_amplitude == 0.0
    assert case.solver.dt == 1e-4 and case.solver.t_end - case.solver.t_transient == 30.0


@pytest.mark.parametrize("name", ["cure_map", "cure_map_strong", "cure_map_wearflat5"])
def test_cure_maps_switch_cpd_on_into_the_developed_stickslip(name, capsys):
    s = load_sweep(SWEEPS / f"{name}.toml")
    state = load_case(SWEEPS / "cure_stickslip_state.toml")
    axes = {a.name: a.values for a in s.grid.axes}
    assert list(axes) == [FA, FT]
    assert s.preset == ("paper_wearflat5_rest" if name.endswith("wearflat5") else "paper")
    if name == "cure_map":  # the Fig. 11 grid, and wider
        assert set(FIG11_FA) <= set(axes[FA]) and set(FIG11_FT) <= set(axes[FT])
        assert max(axes[FA]) > max(FIG11_FA) and max(axes[FT]) > max(FIG11_FT)
    elif name == "cure_map_strong":
        assert min(axes[FA]) > 20e3
    t_on = None
    for i in range(s.grid.size):
        p = merged_params(s.preset, s.grid.overrides(i))
        check_hard_rock(p)
        assert p.initial_state == "rest" and p.initial_bit_rotary_speed_perturbation == 0.0
        assert p.impact_frequency == 20.0
        # the same stick-slip as the saved state's run, up to t_on
        assert p.impact_start_time == state.solver.t_end
        assert ramp_gain(2 * math.pi * p.impact_frequency * p.impact_ramp_time) < 1e-6
        assert p.impact_stop_time == math.inf
        t_on = p.impact_start_time
    assert (s.solver.dt, s.solver.t_end, s.solver.t_transient) == (1e-4, t_on + 300.0,
                                                                  t_on + 270.0)
    assert s.output.traces == ("bit_rotary_speed",) or list(s.output.traces) == [
        "bit_rotary_speed"]
    assert cli.main([str(SWEEPS / f"{name}.toml"), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert f"grid: {s.grid.size} points" in out and "will fail" not in out


@pytest.fixture(scope="module")
def short_state(tmp_path_factory):
    """The stick-slip state's case cut to 0.2 s (the same string, so the same node count and
    delay ring), standing in for results/cure_stickslip_state.nc."""
    text = (SWEEPS / "cure_stickslip_state.toml").read_text()
    for key, value in (("t_end", "0.2"), ("t_transient", "0.1")):
        text, n = re.subn(rf"(?m)^{key}\s*=.*$", f"{key} = {value}", text)
        assert n == 1
    out = tmp_path_factory.mktemp("state") / "state.nc"
    run_case(parse_case(text), out)
    return out


def regime_text(state: Path) -> str:
    text = (SWEEPS / "regime_map.toml").read_text()
    text, n = re.subn(r'(?m)^from_file = "results/cure_stickslip_state.nc"',
                      f'from_file = "{state}"', text)
    assert n == 1
    return text


def test_regime_map_runs_each_point_from_five_starts(short_state, tmp_path, capsys):
    s = parse_sweep(regime_text(short_state), str(SWEEPS / "regime_map.toml"))
    axes = {a.name: a for a in s.grid.axes}
    assert list(axes) == [FA, FT, "start"] and s.preset == "paper"
    assert set(axes[FA].values) <= set(FIG11_FA) and set(axes[FT].values) <= set(FIG11_FT)
    start = axes["start"].sets
    kinds = list(start["initial_state"])
    assert sorted(set(kinds)) == ["file", "rest", "steady"]
    seeds = [v for v, k in zip(start["initial_bit_rotary_speed_perturbation"], kinds)
             if k == "steady"]
    assert min(seeds) < 0 < max(seeds) and len({abs(v) for v in seeds}) >= 2  # signs, sizes
    state = load_case(SWEEPS / "cure_stickslip_state.toml")
    for i in range(s.grid.size):
        p = merged_params(s.preset, s.grid.overrides(i))
        check_hard_rock(p)
        if p.initial_state == "file":  # the CPD tool ramps on at the saved state's time
            assert p.impact_start_time == state.solver.t_end
            assert ramp_gain(2 * math.pi * p.impact_frequency * p.impact_ramp_time) < 1e-6
        else:  # the paper's runs: the impacts from t = 0
            assert p.impact_start_time == p.impact_ramp_time == 0.0
    assert s.solver.t_end > state.solver.t_end and s.solver.t_end - s.solver.t_transient == 30.0
    sweep = tmp_path / "regime_map.toml"
    sweep.write_text(regime_text(short_state))
    assert cli.main([str(sweep), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert f"grid: {s.grid.size} points" in out and "will fail" not in out


def test_the_wear_flat_preset_is_paper_with_a_5_mm_flat_from_rest():
    paper, worn = merged_params("paper", {}), merged_params("paper_wearflat5_rest", {})
    changed = {k for k in vars(paper) if getattr(paper, k) != getattr(worn, k)}
    assert changed == {"wear_flat_length", "initial_state",
                       "initial_bit_rotary_speed_perturbation"}
    assert (worn.wear_flat_length, worn.initial_state) == (5e-3, "rest")
