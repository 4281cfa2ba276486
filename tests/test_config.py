"""Bad input is rejected before anything compiles or runs, with the key, value and range."""
import math

import numpy as np
import pytest

from cpd_sweep.config import parse_case
from cpd_sweep.model.params import make_params
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Solver

CASE = """
[case]
name = "t"
preset = "{preset}"
[params]
{params}
[solver]
{solver}
"""


def case(params="", solver="t_end = 1.0", preset="hard"):
    return parse_case(CASE.format(params=params, solver=solver, preset=preset))


@pytest.mark.parametrize("text, words", [
    ("feed_velocty = 0.002", ["params.feed_velocty", "did you mean 'feed_velocity'"]),
    ("pipe_outer_diameter = 127", ["params.pipe_outer_diameter = 127", "[0.01, 1] m",
                                   "metres"]),
    ("pipe_length = -10.0", ["params.pipe_length = -10.0", "(0, 20000] m"]),
    ("collar_length = -1.0", ["params.collar_length", "[0, 10000] m"]),
    ("pipe_inner_diameter = 0.2", ["params.pipe_inner_diameter = 0.2", "smaller than",
                                   "pipe_outer_diameter"]),
    ("blade_count = 0", ["params.blade_count = 0", "[1, 50]"]),
    ("blade_count = 4.5", ["params.blade_count = 4.5", "whole number"]),
    ("impact_waveform = 'square'", ["params.impact_waveform", "'sine'", "'half_sine'"]),
    ("rotary_speed_rpm = 120\nrotary_speed = 12.0", ["rotary_speed_rpm", "not both"]),
    ("element_length = 0.0", ["params.element_length = 0.0"]),
    ("bit_radius = 'big'", ["params.bit_radius = 'big'", "must be a number"]),
])
def test_bad_parameters_name_the_key_and_range(text, words):
    with pytest.raises(ValueError) as err:
        case(params=text)
    for w in words:
        assert w in str(err.value)


@pytest.mark.parametrize("text, words", [
    ("t_end = 10.0\nt_transient = 10.0", ["solver.t_transient = 10.0", "[0, t_end = 10.0)"]),
    ("t_end = 1.0\nd_t = 1e-4", ["solver.d_t", "did you mean 'dt'"]),
    ("dt = 'fast'", ["solver.dt = 'fast'", "auto"]),
    ("dt = -1e-4", ["solver.dt = -0.0001"]),
])
def test_bad_solver_settings(text, words):
    with pytest.raises(ValueError) as err:
        case(solver=text)
    for w in words:
        assert w in str(err.value)


def test_unknown_sections_and_presets():
    with pytest.raises(ValueError, match="paramz: unknown key.*did you mean 'params'"):
        parse_case("[paramz]\nx = 1\n")
    with pytest.raises(ValueError, match="case.preset = 'hrad'.*did you mean 'hard'"):
        case(preset="hrad")
    with pytest.raises(ValueError, match="not valid TOML"):
        parse_case("[case\n")


def test_sections_and_lumped_are_checked():
    with pytest.raises(ValueError, match=r"params.sections\[0\].inner_diameter"):
        make_params({"sections": [{"length": 100.0, "outer_diameter": 0.1,
                                   "inner_diameter": 0.1}]})
    with pytest.raises(ValueError, match=r"params.sections\[0\].lenght: unknown key"):
        make_params({"sections": [{"lenght": 100.0, "outer_diameter": 0.1,
                                   "inner_diameter": 0.05}]})
    with pytest.raises(ValueError, match="cannot be combined with pipe_length"):
        make_params({"pipe_length": 100.0, "sections": [{"length": 100.0, "outer_diameter": 0.1,
                                                         "inner_diameter": 0.05}]})
    with pytest.raises(ValueError, match="element_axial_stiffness: has 2 values, needs 1"):
        make_params({"lumped": {"node_mass": [1.0, 2.0], "node_inertia": [1.0, 1.0],
                                "element_axial_stiffness": [1.0, 2.0],
                                "element_torsional_stiffness": [1.0]}})


def test_a_section_or_lumped_block_that_is_no_table_is_named():
    with pytest.raises(ValueError, match=r"^params.sections\[0\] = 100.0: must be a table"):
        make_params({"sections": [100.0]})
    with pytest.raises(ValueError, match=r"^params.lumped = \[1.0, 2.0\]: must be a table"):
        make_params({"lumped": [1.0, 2.0]})
    with pytest.raises(ValueError, match=r"params.lumped.node_mas: unknown key.*'node_mass'"):
        make_params({"lumped": {"node_mas": [1.0]}})


def test_a_lumped_string_has_no_node_depths():
    """Masses and stiffnesses carry no lengths: depth [m] is NaN, not the node number."""
    from cpd_sweep.model.chain import build_chain
    chain = build_chain(make_params({"lumped": {
        "node_mass": [1e3, 2e3], "node_inertia": [10.0, 20.0],
        "element_axial_stiffness": [1e6], "element_torsional_stiffness": [1e3]}}))
    assert chain.depth.shape == (2,) and np.isnan(chain.depth).all()


def test_dt_above_the_stability_limit_states_the_limit():
    p = make_params({"intrinsic_specific_energy": 50e6, "contact_stress": 50e6})
    from cpd_sweep.model.chain import build_chain
    from cpd_sweep.model.stability import stability_limit
    limit = stability_limit(p, build_chain(p))
    with pytest.raises(ValueError) as err:
        run_point(p, Solver(dt=1.01 * limit, t_end=1.0))
    assert "solver.dt" in str(err.value) and f"{limit:.4g} s" in str(err.value)
    run_point(p, Solver(dt=0.99 * limit, t_end=0.05))  # just below: accepted


def test_rpm_alias_and_presets_merge():
    c = case(params="rotary_speed_rpm = 60", preset="soft")
    assert c.params.rotary_speed == pytest.approx(2 * math.pi)
    assert c.params.intrinsic_specific_energy == 50e6  # from the preset
    c = case(params="intrinsic_specific_energy = 70e6", preset="soft")
    assert c.params.intrinsic_specific_energy == 70e6  # [params] wins over the preset


def test_every_shipped_preset_loads_and_explains_its_values():
    """Presets are validated like case files, and every value they set carries a rationale
    (the issue: "each chosen value gets a line of rationale in the preset file")."""
    import tomllib
    from importlib import resources

    from cpd_sweep.config import list_presets, merged_params
    assert {"soft", "hard", "paper", "paper_stickslip"} <= set(list_presets())
    for name in list_presets():
        text = (resources.files("cpd_sweep") / "presets" / f"{name}.toml").read_text()
        values = tomllib.loads(text)["params"]
        merged_params(name, {})  # raises on a bad key or value
        lines = {line.split("=")[0].strip(): line for line in text.splitlines()
                 if "=" in line and not line.lstrip().startswith("#")}
        for key in values:
            line = lines[key]
            explained = "#" in line.split("=", 1)[1]
            above = text.splitlines()[text.splitlines().index(line) - 1].lstrip()
            assert explained or above.startswith("#"), f"{name}: {key} has no rationale"


def test_an_edited_preset_is_read_again_and_callers_get_copies(tmp_path, monkeypatch):
    # the preset cache is keyed by the file's mtime and size: an edit is seen at the next call
    import os

    from cpd_sweep import config
    (tmp_path / "mine.toml").write_text("[params]\nbit_mass = 100.0\n")
    monkeypatch.setattr(config, "presets_folder", lambda: tmp_path)
    first = config.preset_values("mine")
    assert first == {"bit_mass": 100.0}
    first["bit_mass"] = 1.0  # a caller changing its copy does not change the cache
    assert config.preset_values("mine") == {"bit_mass": 100.0}
    stamp = os.stat(tmp_path / "mine.toml").st_mtime_ns
    (tmp_path / "mine.toml").write_text("[params]\nbit_mass = 250.25\n")
    os.utime(tmp_path / "mine.toml", ns=(stamp, stamp))  # same mtime: the size tells
    assert config.preset_values("mine") == {"bit_mass": 250.25}
    (tmp_path / "mine.toml").write_text("[params]\nbit_mass = 350.25\n")
    os.utime(tmp_path / "mine.toml", ns=(stamp + 10**9, stamp + 10**9))  # same size, new mtime
    assert config.preset_values("mine") == {"bit_mass": 350.25}
    (tmp_path / "nested.toml").write_text("[params]\nsections = [{length = 1.0}]\n")
    nested = config.preset_values("nested")
    nested["sections"][0]["length"] = 2.0  # a deep copy where values are not plain
    assert config.preset_values("nested")["sections"][0]["length"] == 1.0
