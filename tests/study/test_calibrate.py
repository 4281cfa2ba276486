"""Calibration: the search recovers known parameters from targets made by the model itself,
bad calibration files are refused with the key named, and the written preset reproduces the
best candidate. Tiny runs (200 m elements, dt 2e-4 s, 0.5 s, synchronous)."""
import tomllib

import numpy as np
import pytest
import xarray as xr

from cpd_sweep import cli
from cpd_sweep.config import merged_params
from cpd_sweep.model.metrics import SUMMARY_NAMES
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver
from cpd_sweep.study.calibrate import calibrate, latin_hypercube, round_grid
from cpd_sweep.study.calibration_file import parse_calibration
from cpd_sweep.sweep.api import make_sweep

TRUE = {"wear_flat_length": 1.5e-3, "intrinsic_specific_energy": 70e6}
FIXED = {"element_length": 200.0}
SOLVER = Solver(dt=2e-4, t_end=0.5)


def model_metrics(overrides, preset="soft"):
    r = run_point(merged_params(preset, overrides), SOLVER, Output(stride=0))
    return dict(zip(SUMMARY_NAMES, r.summary))


def calibration_text(wob, tob, rounds=6, extra="", rel_tolerance=0.005):
    wob, tob = float(wob), float(tob)
    return f"""
[calibration]
name = "recover"
description = "synthetic recovery"
preset = "soft"
rounds = {rounds}
points_per_round = 16
seed = 3
[params]
element_length = 200.0
[free.wear_flat_length]
low = 2e-4
high = 5e-3
scale = "log"
[free.intrinsic_specific_energy]
low = 20e6
high = 200e6
[[target]]
metric = "wob_mean"
value = {wob!r}
tolerance = {rel_tolerance * wob!r}
[[target]]
metric = "tob_mean"
value = {tob!r}
tolerance = {rel_tolerance * tob!r}
weight = 2.0
{extra}
[solver]
dt = 2e-4
t_end = 0.5
"""


@pytest.fixture(scope="module")
def recovered(tmp_path_factory):
    truth = model_metrics({**FIXED, **TRUE})
    cal = parse_calibration(calibration_text(truth["wob_mean"], truth["tob_mean"]))
    out = tmp_path_factory.mktemp("cal")
    return cal, calibrate(cal, out, scheduler="synchronous"), out


def test_recovers_known_parameters_from_synthetic_targets(recovered):
    cal, res, _ = recovered
    for name, true in TRUE.items():
        assert res.best[name] == pytest.approx(true, rel=0.03), name
    assert res.within.all()
    # the refinement helped: the last round's best beats the first round's best
    ds = res.dataset
    assert float(ds.loss.where(ds["round"] == cal.rounds).min()) < float(
        ds.loss.where(ds["round"] == 1).min())


def test_results_file_holds_every_point_with_round_loss_and_targets(recovered):
    cal, res, out = recovered
    ds = xr.load_dataset(out / "recover_calibration.nc")
    assert ds.sizes["candidate"] == cal.rounds * cal.points_per_round
    assert sorted(set(ds["round"].values.tolist())) == list(range(1, cal.rounds + 1))
    for name in TRUE:
        assert ds[name].dims == ("candidate",)
    assert np.isfinite(ds.loss).all()
    assert "wob_mean" in ds.attrs["targets"] and ds.attrs["best_candidate"] in ds.candidate
    assert float(ds.loss.min()) == pytest.approx(res.best_loss)
    # later rounds stay inside the box searched
    assert ds.wear_flat_length.min() >= 2e-4 and ds.wear_flat_length.max() <= 5e-3


def test_written_preset_reproduces_the_best_candidate(recovered):
    cal, res, out = recovered
    text = (out / "recover.toml").read_text()
    doc = tomllib.loads(text)
    assert doc["description"] == "synthetic recovery"
    params = doc["params"]
    assert params["wear_flat_length"] == res.best["wear_flat_length"]
    assert params["contact_stress"] == 50e6  # from the soft preset: the file stands alone
    for name in TRUE:  # one rationale comment per calibrated value
        line = next(ln for ln in text.splitlines() if ln.startswith(name + " ="))
        assert "searched [" in line and "within tolerance: yes" in line
    got = model_metrics(params, preset=None)  # loaded by config.merged_params
    ds = xr.load_dataset(out / "recover_calibration.nc")
    best = ds.sel(candidate=ds.attrs["best_candidate"])
    for metric in ("wob_mean", "tob_mean"):
        assert got[metric] == pytest.approx(float(best[metric]), rel=1e-6)


def test_cases_with_different_keys_are_filled_with_base_values():
    extra = """
[[target]]
metric = "Sa"
value = 0.1
tolerance = 0.05
case = {axial_impact_amplitude = 5e3}
[[target]]
metric = "S1"
value = 0.1
tolerance = 0.05
case = {impact_frequency = 30.0, axial_impact_amplitude = 5e3}
[[target]]
metric = "rop"
value = 0.002
tolerance = 1e-4
case = {axial_impact_amplitude = 5e3}
"""
    cal = parse_calibration(calibration_text(1e4, 500.0, extra=extra))
    assert len(cal.cases) == 3  # {}, {Fa}, {Fa, f}: equal cases share one run
    grid = make_sweep(**round_grid(cal, 1, ["a", "b"],
                                   np.array([[1e-3, 5e7], [2e-3, 6e7]]))).grid
    case = next(a for a in grid.axes if a.name == "case")
    assert list(case.sets["axial_impact_amplitude"]) == [0.0, 5e3, 5e3]
    assert list(case.sets["impact_frequency"]) == [20.0, 20.0, 30.0]  # 20 Hz: the base value
    assert grid.size == 6


@pytest.mark.parametrize("old, new, key", [
    ("[free.wear_flat_length]", "[free.wear_flat_lenght]", "free.wear_flat_lenght"),
    ("low = 20e6", "low = 300e6", "free.intrinsic_specific_energy.low"),
    ("low = 20e6", "low = 200e6", "free.intrinsic_specific_energy.low"),
    ("high = 5e-3", "high = 0.5", "free.wear_flat_length.high"),  # outside the field's range
    ('metric = "tob_mean"', 'metric = "tob_meen"', "target[1].metric"),
    ("weight = 2.0", "weight = 2.0\ncolour = 1", "target[1].colour"),
    ("tolerance = ", "tolerance = 0.0 #", "target[0].tolerance"),
    ("tolerance = ", "tolerance = -1.0 #", "target[0].tolerance"),
    ('scale = "log"', 'scale = "logarithmic"', "free.wear_flat_length.scale"),
    ("[params]", "[params]\nwear_flat_length = 1e-3", "free.wear_flat_length"),
    ("rounds = 6", "rounds = 0", "calibration.rounds"),
])
def test_bad_calibration_files_name_the_key(old, new, key):
    good = calibration_text(1e4, 500.0)
    assert old in good
    parse_calibration(good)
    with pytest.raises(ValueError) as err:
        parse_calibration(good.replace(old, new, 1))
    assert str(err.value).startswith(key), str(err.value)


def test_latin_hypercube_has_one_point_per_stratum():
    u = latin_hypercube(16, 3, np.random.default_rng(0))
    assert u.shape == (16, 3) and (u >= 0).all() and (u < 1).all()
    for j in range(3):
        assert sorted(np.floor(u[:, j] * 16).astype(int).tolist()) == list(range(16))
    assert not np.array_equal(u, latin_hypercube(16, 3, np.random.default_rng(1)))


def test_command_line(tmp_path, capsys):
    # exit 0 when the best candidate meets every target, 1 when it does not, 2 for a bad file
    truth = model_metrics({**FIXED, **TRUE})
    path = tmp_path / "c.toml"
    path.write_text(calibration_text(truth["wob_mean"], truth["tob_mean"], rounds=2,
                                     rel_tolerance=0.5))  # +-50 %: any sensible search meets it
    code = cli.main(["calibrate", str(path), "-o", str(tmp_path / "out"), "-q"])
    printed = capsys.readouterr().out
    assert "within tolerance" in printed and "wob_mean" in printed
    assert (tmp_path / "out" / "recover_calibration.nc").exists()
    assert (tmp_path / "out" / "recover.toml").exists()
    assert code == 0, printed
    # 1000 times the true WOB: no wear flat in the box carries it
    path.write_text(calibration_text(1e3 * truth["wob_mean"], truth["tob_mean"], rounds=1))
    code = cli.main(["calibrate", str(path), "-o", str(tmp_path / "out"), "-q",
                     "--scheduler", "synchronous"])  # one cluster start-up per test is enough
    printed = capsys.readouterr().out
    assert code == 1, printed
    assert any(line.startswith("wob_mean") and line.rstrip().endswith("no")
               for line in printed.splitlines()), printed
    path.write_text(calibration_text(1e4, 500.0).replace('"tob_mean"', '"nope"'))
    assert cli.main(["calibrate", str(path), "-o", str(tmp_path / "out")]) == 2
    assert "target[1].metric" in capsys.readouterr().err


def test_the_rounds_run_on_the_sweeps_default_scheduler(tmp_path, monkeypatch, capsys):
    # threads, as sweeps: not a LocalCluster started and stopped per round
    from cpd_sweep.sweep import engine
    seen, real = [], engine.execute

    def spy(sweep, out, **options):
        seen.append(sweep.compute.scheduler)
        return real(sweep, out, **options)

    monkeypatch.setattr(engine, "execute", spy)
    truth = model_metrics({**FIXED, **TRUE})
    path = tmp_path / "c.toml"
    path.write_text(calibration_text(truth["wob_mean"], truth["tob_mean"], rounds=1,
                                     rel_tolerance=0.5))
    assert cli.main(["calibrate", str(path), "-o", str(tmp_path / "cli"), "-q"]) == 0
    calibrate(parse_calibration(path.read_text()), tmp_path / "api")
    assert seen == ["threads", "threads"]
