"""Bad input of every kind gets `error: <file or key>: <what is wrong>`, exit 2, no traceback,
and leaves an existing results file byte for byte (issue 10): case files, sweep files,
command-line and Python arguments, checked before anything is computed.

The command-line rows run in-process through ``cli.main`` (fast); a few run in real
subprocesses to show that no traceback reaches the terminal. Nothing here compiles or runs a
kernel: every row is refused before that.
"""
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from sweep.test_sweep_files import ROOT, edit  # tests/sweep/ (tests/ is on sys.path)
from sweep.test_sweep_files import TINY as SWEEP

from cpd_sweep import cli
from cpd_sweep.model.params import make_params
from cpd_sweep.model.point import run_point
from cpd_sweep.model.solver import Output, Solver
from cpd_sweep.run import run_case, simulate
from cpd_sweep.study import paper
from cpd_sweep.sweep.engine import execute
from cpd_sweep.sweep.preflight import PathError
from cpd_sweep.sweep.sweepfile import load_sweep, parse_sweep

# A short case: 9-node string (hard preset, 200 m elements), 0.2 s at dt 2e-4.
CASE = """
[case]
name = "tiny"
preset = "hard"
[params]
element_length = 200.0
[solver]
dt = 2e-4
t_end = 0.2
[output]
stride = 5
"""
OLD = b"an earlier result, which must survive"
RANDOM = bytes(np.random.default_rng(7).integers(0, 256, 300, dtype=np.uint8))


def case(old, new):
    return edit(CASE, old, new)


def sweep(old, new):
    return edit(SWEEP, old, new)


# (id, input file text or bytes, arguments after the file, words the first line must hold);
# in the arguments {out} is the existing results file, {dir} a folder, {ro} a folder this
# process cannot write in. Without -o in the arguments, "-o {out}" is added.
ROWS = [
    # --- case files: solver, output ---
    ("case dt inf", case("dt = 2e-4", "dt = inf"), [], ["solver.dt = inf", "finite"]),
    ("case dt nan", case("dt = 2e-4", "dt = nan"), [], ["solver.dt = nan"]),
    ("case dt above limit", case("dt = 2e-4", "dt = 0.01").replace("element_length = 200.0",
                                                                   "element_length = 25.0"),
     [], ["solver.dt = 0.01 s", "stability limit"]),
    ("case dt zero", case("dt = 2e-4", "dt = 0.0"), [], ["solver.dt = 0.0"]),
    ("case dt bool", case("dt = 2e-4", "dt = true"), [], ["solver.dt = True"]),
    ("case t_end inf", case("t_end = 0.2", "t_end = inf"), [], ["solver.t_end = inf"]),
    ("case t_end nan", case("t_end = 0.2", "t_end = nan"), [], ["solver.t_end = nan"]),
    ("case t_end 1e7", case("t_end = 0.2", "t_end = 1e7"), [],
     ["solver.t_end = 10000000.0 s", "TiB of memory", "output.stride"]),
    ("case t_end string", case("t_end = 0.2", "t_end = '1'"), [], ["solver.t_end = '1'"]),
    ("case too many steps", case("dt = 2e-4", "dt = 1e-300"), [], ["solver.t_end = 0.2 s",
                                                                  "steps"]),
    ("case t_transient inf", case("t_end = 0.2", "t_end = 0.2\nt_transient = inf"), [],
     ["solver.t_transient = inf"]),
    ("case t_transient past end", case("t_end = 0.2", "t_end = 0.2\nt_transient = 0.3"), [],
     ["solver.t_transient = 0.3"]),
    ("case dt_safety", case("dt = 2e-4", "dt = 'auto'\ndt_safety = 2.0"), [],
     ["solver.dt_safety = 2.0"]),
    ("case history_sectors", case("t_end = 0.2", "t_end = 0.2\nhistory_sectors = 1.0"), [],
     ["solver.history_sectors = 1.0"]),
    ("case solver key typo", case("t_end = 0.2", "t_ned = 0.2"), [], ["solver.t_ned"]),
    ("case stride negative", case("stride = 5", "stride = -1"), [], ["output.stride = -1"]),
    ("case stride float", case("stride = 5", "stride = 1.5"), [], ["output.stride = 1.5"]),
    ("case time_epoch not a date", case("stride = 5", 'stride = 5\ntime_epoch = "t0"'), [],
     ["output.time_epoch = 't0'", "ISO 8601"]),
    # --- case files: malformed documents ---
    ("case random bytes", RANDOM, [], ["{file}", "not a text file", "UTF-8"]),
    ("case not toml", "[case\nname = 1", [], ["{file}", "not valid TOML"]),
    ("case empty", "", [], ["{file}", "needs a [case] or a [sweep]"]),
    ("case params = 5", "params = 5\n" + CASE.replace("[params]\nelement_length = 200.0", ""),
     [], ["params = 5", "must be a table"]),
    ("case params = 'x'", 'params = "x"\n' + CASE.replace("[params]\nelement_length = 200.0", ""),
     [], ["params = 'x'", "must be a table"]),
    ("case preset = 5", case('preset = "hard"', "preset = 5"), [], ["case.preset = 5"]),
    ("case preset typo", case('preset = "hard"', 'preset = "hrad"'), [],
     ["case.preset = 'hrad'", "did you mean 'hard'"]),
    ("case case = 5", "case = 5\n", [], ["case = 5"]),
    ("case solver = 5", "solver = 5\n" + CASE.replace("[solver]\ndt = 2e-4\nt_end = 0.2", ""),
     [], ["solver = 5"]),
    ("case output = 5", "output = 5\n" + CASE.replace("[output]\nstride = 5", ""), [],
     ["output = 5"]),
    ("case severity = 5", "severity = 5\n" + CASE, [], ["severity = 5"]),
    ("case unknown table", CASE + "[paramz]\nx = 1\n", [], ["paramz", "did you mean 'params'"]),
    # --- case files: parameters ---
    ("case element longer than pipe", case("element_length = 200.0", "element_length = 5000.0"),
     [], ["params.element_length = 5000.0 m", "pipe_length = 1800.0 m"]),
    ("case element too short for memory", case("element_length = 200.0",
                                                "element_length = 0.02"), [],
     ["params.element_length = 0.02 m", "nodes", "memory"]),
    ("case sections = 5", case("element_length = 200.0", "sections = 5"), [],
     ["params.sections"]),
    ("case sections = [5]", case("element_length = 200.0", "sections = [5]"), [],
     ["params.sections[0] = 5"]),
    ("case lumped = 5", case("element_length = 200.0", "lumped = 5"), [], ["params.lumped = 5"]),
    ("case lumped strings", case("element_length = 200.0", 'lumped = {node_mass = "x", '
                                 'node_inertia = [1.0], element_axial_stiffness = [], '
                                 'element_torsional_stiffness = []}'), [],
     ["params.lumped.node_mass"]),
    ("case parameter typo", case("element_length = 200.0", "feed_velocty = 0.002"), [],
     ["params.feed_velocty", "did you mean 'feed_velocity'"]),
    ("case parameter string", case("element_length = 200.0", "bit_radius = 'big'"), [],
     ["params.bit_radius = 'big'"]),
    ("case parameter nan", case("element_length = 200.0", "rotary_speed = nan"), [],
     ["params.rotary_speed = nan"]),
    ("case diameters", case("element_length = 200.0", "pipe_inner_diameter = 0.2"), [],
     ["params.pipe_inner_diameter = 0.2", "pipe_outer_diameter"]),
    ("case waveform", case("element_length = 200.0", "impact_waveform = 5"), [],
     ["params.impact_waveform = 5"]),
    # --- sweep files ---
    ("sweep t_end inf", sweep("t_end = 0.3", "t_end = inf"), [], ["solver.t_end = inf"]),
    ("sweep dt inf", sweep("dt = 2e-4", "dt = inf"), [], ["solver.dt = inf"]),
    ("sweep t_end 1e7 traces", sweep("t_end = 0.3", "t_end = 1e7"), [],
     ["solver.t_end = 10000000.0 s", "memory", "output.stride"]),
    ("sweep random bytes", RANDOM, ["sweep"], ["{file}", "not a text file"]),
    ("sweep params = 5", "params = 5\n" + SWEEP.replace(
        "[params]\nelement_length = 200.0\ninitial_bit_rotary_speed_perturbation = 0.5", ""),
     [], ["params = 5"]),
    ("sweep preset = 5", sweep('preset = "hard"', "preset = 5"), [], ["sweep.preset = 5"]),
    ("sweep only [case]", CASE, ["sweep"], ["case: this is a case file", "run FILE"]),
    ("sweep stop inf", sweep("axial_impact_amplitude = [5e3, 0.0]",
                             "axial_impact_amplitude = {start = 0.0, stop = inf, num = 3}"), [],
     ["axes.axial_impact_amplitude.stop = inf"]),
    ("sweep start nan", sweep("axial_impact_amplitude = [5e3, 0.0]",
                              "axial_impact_amplitude = {start = nan, stop = 1.0, num = 3}"), [],
     ["axes.axial_impact_amplitude.start = nan"]),
    ("sweep num float", sweep("axial_impact_amplitude = [5e3, 0.0]",
                              "axial_impact_amplitude = {start = 0.0, stop = 1.0, num = 1e9}"),
     [], ["axes.axial_impact_amplitude.num = 1000000000.0"]),
    ("sweep num 1e9", sweep("axial_impact_amplitude = [5e3, 0.0]",
                            "axial_impact_amplitude = {start = 0.0, stop = 1.0, "
                            "num = 1000000000}"), [],
     ["axes.axial_impact_amplitude.num = 1000000000", "1000000"]),
    ("sweep grid too big", sweep("axial_impact_amplitude = [5e3, 0.0]",
                                 "axial_impact_amplitude = {start = 0.0, stop = 1.0, num = 2000}"
                                 "\nfeed_velocity = {start = 0.001, stop = 0.002, num = 2000}"),
     [], ["axes: the grid has 4000000 points", "--max-points"]),
    ("sweep axes = 5", "axes = 5\n" + SWEEP[:SWEEP.index("[axes]")]
     + SWEEP[SWEEP.index("[solver]"):], [], ["axes: needs at least one axis"]),
    ("sweep empty axis", sweep("axial_impact_amplitude = [5e3, 0.0]",
                               "axial_impact_amplitude = []"),
     [], ["axes.axial_impact_amplitude: empty axis"]),
    ("sweep zipped length", sweep("impact_frequency = [20.0, 30.0]", "impact_frequency = [20.0]"),
     [], ["axes.mode.impact_frequency: has 1 values"]),
    ("sweep reserved label", sweep("[axes.mode]", "[axes.status]"), [], ["axes.status"]),
    ("sweep unknown axis", sweep("axial_impact_amplitude = [5e3, 0.0]",
                                 "axial_impact_amplitud = [5e3, 0.0]"),
     [], ["axes.axial_impact_amplitud", "did you mean"]),
    ("sweep traces auto dt", sweep("dt = 2e-4", 'dt = "auto"'), [], ["output.traces"]),
    ("sweep bad reference", sweep('reference = {mode = "none"}', 'reference = {mode = "off"}'),
     [], ["output.reference.mode = 'off'"]),
    ("sweep scheduler gpu", sweep('scheduler = "synchronous"', 'scheduler = "gpu"'), [],
     ["compute.scheduler = 'gpu'"]),
    ("sweep workers 0", sweep('scheduler = "synchronous"', 'scheduler = "synchronous"\n'
                              'workers = 0'), [], ["compute.workers = 0"]),
    ("sweep summary unknown", sweep("[output]", '[output]\nsummary = ["S9"]'), [],
     ["output.summary: unknown name 'S9'"]),
    ("sweep time_epoch number", sweep("[output]", "[output]\ntime_epoch = 2000"), [],
     ["output.time_epoch = 2000", "ISO 8601"]),
    ("sweep time_epoch with a zone", sweep("[output]", "[output]\ntime_epoch = "
                                           "2000-01-01T00:00:00+02:00"), [],
     ["output.time_epoch", "in UTC"]),
    ("sweep bad name", sweep('name = "tiny"', 'name = "a/b"'), [], ["sweep.name = 'a/b'"]),
    ("sweep element axis longer than pipe",
     sweep("axial_impact_amplitude = [5e3, 0.0]", "element_length = [50.0, 5000.0]").replace(
         "element_length = 200.0\n", ""), [],
     ["axes.element_length = 5000.0 m", "pipe_length = 1800.0 m"]),
    ("sweep diameters only in combination",  # inner 0.11 fails with the 'b' label's 0.1 only
     sweep("axial_impact_amplitude = [5e3, 0.0]\n[axes.mode]\nlabels = [\"none\", \"cpd\"]",
           "pipe_inner_diameter = [0.05, 0.11]\n[axes.mode]\nlabels = [\"none\", \"cpd\"]\n"
           "pipe_outer_diameter = [0.12, 0.1]"), [],
     ["axes.pipe_inner_diameter = 0.11", "mode = 'cpd'"]),
    # --- command-line arguments ---
    ("cli --scheduler gpu", SWEEP, ["--scheduler", "gpu"], ["--scheduler = 'gpu'"]),
    ("cli --scheduler gpu dry run", SWEEP, ["--scheduler", "gpu", "--dry-run"],
     ["--scheduler = 'gpu'"]),
    ("cli --workers 0", SWEEP, ["--workers", "0"], ["argument --workers: '0'", ">= 1"]),
    ("cli --workers x", SWEEP, ["--workers", "x"], ["argument --workers"]),
    ("cli --max-points 0", SWEEP, ["--max-points", "0"], ["argument --max-points"]),
    ("cli --max-points 3", SWEEP, ["--max-points", "3"], ["axes: the grid has 4 points", "3"]),
    ("cli --resume --fresh", SWEEP, ["--resume", "--fresh"], ["--resume and --fresh"]),
    ("cli unknown option", SWEEP, ["--bogus"], ["unrecognized arguments: --bogus"]),
    ("cli case with --dry-run", CASE, ["--dry-run"], ["{file}", "--dry-run"]),
    ("cli case -o directory", CASE, ["-o", "{dir}"], ["{dir}", "is a directory"]),
    ("cli sweep -o directory", SWEEP, ["-o", "{dir}"], ["{dir}", "is a directory"]),
    ("cli dry run -o directory", SWEEP, ["-o", "{dir}", "--dry-run"], ["{dir}", "directory"]),
    ("cli case -o read-only", CASE, ["-o", "{ro}/x.nc"], ["{ro}/x.nc", "cannot write"]),
    ("cli sweep -o read-only", SWEEP, ["-o", "{ro}/x.nc"], ["{ro}/x.nc", "cannot write"]),
    ("cli case -o under a file", CASE, ["-o", "{out}/x.nc"], ["{out}/x.nc", "not a folder"]),
    ("cli missing file", None, [], ["{file}", "No such file"]),
]


@pytest.fixture(scope="module")
def unwritable():
    """A folder this process cannot create files in (a read-only one; /sys for root)."""
    with tempfile.TemporaryDirectory() as tmp:
        ro = Path(tmp) / "ro"
        ro.mkdir()
        ro.chmod(0o555)
        for folder in (ro, Path("/sys")):
            try:
                fd, probe = tempfile.mkstemp(dir=folder)
            except OSError:
                yield folder
                break
            os.close(fd)
            os.unlink(probe)
        else:
            pytest.skip("no folder this process cannot write in (root without /sys)")
        ro.chmod(0o755)


def _layout(folder: Path) -> dict:
    return {p: p.read_bytes() if p.is_file() else None for p in folder.rglob("*")}


def _argv(text, extra, tmp_path, ro):
    """Write the input file and the existing result; the command line of one row."""
    f = tmp_path / "input.toml"
    if isinstance(text, bytes):
        f.write_bytes(text)
    elif text is not None:
        f.write_text(text)
    (tmp_path / "out.nc").write_bytes(OLD)
    (tmp_path / "folder").mkdir()
    subs = {"{file}": str(f), "{out}": str(tmp_path / "out.nc"),
            "{dir}": str(tmp_path / "folder"), "{ro}": str(ro)}

    def fill(word):
        for k, v in subs.items():
            word = word.replace(k, v)
        return word
    extra = [fill(a) for a in extra]
    command = [a for a in extra if a in ("sweep", "run")]
    options = [a for a in extra if a not in ("sweep", "run")]
    if "-o" not in options:
        options += ["-o", subs["{out}"]]
    return command + [str(f)] + options, fill


def _after_announce(err: str) -> str:
    """The first line of stderr after the run's opening "<name>: reading <file>, then ..."
    line (printed before the checks, so that a run says something within a second)."""
    lines = [line for line in err.splitlines() if ": reading " not in line
             or not line.endswith(" ...")]
    return lines[0] if lines else ""


def _assert_refused(code, out, err, words, fill, before, tmp_path):
    assert code == 2, (code, err)
    assert "Traceback" not in out + err
    first = _after_announce(err)
    assert first.startswith("error: "), err
    for w in words:
        assert fill(w) in first, (w, first)
    assert (tmp_path / "out.nc").read_bytes() == OLD
    assert _layout(tmp_path) == before  # nothing written, no journal, no temporary file


@pytest.mark.parametrize("text, extra, words", [r[1:] for r in ROWS], ids=[r[0] for r in ROWS])
def test_bad_input_on_the_command_line(text, extra, words, tmp_path, monkeypatch, capsys,
                                       unwritable):
    monkeypatch.chdir(tmp_path)
    argv, fill = _argv(text, extra, tmp_path, unwritable)
    before = _layout(tmp_path)
    try:
        code = cli.main(argv)
    except SystemExit as exc:  # argparse
        code = exc.code
    out, err = capsys.readouterr()
    _assert_refused(code, out, err, words, fill, before, tmp_path)


SUBPROCESS = ["case dt inf", "case random bytes", "sweep t_end inf",
              "cli sweep -o directory", "cli --scheduler gpu"]


def test_no_traceback_reaches_the_terminal(tmp_path, unwritable):
    """The same rows through real processes, started together (each pays the imports)."""
    rows = {r[0]: r for r in ROWS}
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    runs = []
    for name in SUBPROCESS:
        folder = tmp_path / name.replace(" ", "_")
        folder.mkdir()
        argv, fill = _argv(*rows[name][1:3], folder, unwritable)
        before = _layout(folder)
        proc = subprocess.Popen([sys.executable, "-m", "cpd_sweep", *argv], cwd=folder, env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        runs.append((proc, rows[name][3], fill, before, folder))
    for proc, words, fill, before, folder in runs:
        out, err = proc.communicate(timeout=300)
        _assert_refused(proc.returncode, out, err, words, fill, before, folder)


# --- compare: only the named study's sweep is scored ---

def _compare_rows(tmp_path):
    fig13 = (ROOT / "sweeps" / "fig13.toml").read_text()
    short = fig13.replace("t_end = 600.0", "t_end = 2.0").replace("t_transient = 570.0",
                                                                  "t_transient = 1.0")
    f = np.array([10.0, 20.0, 30.0, 40.0, 50.0])

    def results(**attrs):
        return xr.Dataset({"Sa": ("impact_frequency", f / 100)},
                          coords={"impact_frequency": f}, attrs=attrs)
    return [
        ("a case run", lambda p: xr.Dataset({"Sa": ((), 0.1)}, attrs={
            "case_toml": "[case]", "title": "tiny"}).to_netcdf(p),
         ["fig13.nc: not the fig13 sweep (it is a single case run, 'tiny')"]),
        ("another sweep", lambda p: results(sweep_name="fig11", sweep_toml=fig13).to_netcdf(p),
         ["fig13.nc: not the fig13 sweep (it is the fig11 sweep)"]),
        ("a shortened run", lambda p: results(sweep_name="fig13", sweep_toml=short).to_netcdf(p),
         ["fig13.nc: not the fig13 sweep", "solver.t_end = 2.0, not 600.0"]),
        ("another grid", lambda p: results(sweep_name="fig13", sweep_toml=fig13.replace(
            "num = 5", "num = 3")).to_netcdf(p), ["fig13.nc: not the fig13 sweep", "grid"]),
        ("a truncated file", lambda p: (results(sweep_name="fig13", sweep_toml=fig13)
                                        .to_netcdf(p), p.write_bytes(p.read_bytes()[:3000])),
         ["fig13.nc: cannot be read"]),
        ("random bytes", lambda p: p.write_bytes(RANDOM), ["fig13.nc: cannot be read"]),
    ]


@pytest.mark.parametrize("k", range(6), ids=[r[0] for r in _compare_rows(Path("."))])
def test_compare_refuses_a_file_that_is_not_the_study(k, tmp_path, capsys):
    name, write, words = _compare_rows(tmp_path)[k]
    results = tmp_path / "results"
    results.mkdir()
    write(results / "fig13.nc")
    table = tmp_path / "table.md"
    table.write_bytes(OLD)
    before = _layout(tmp_path)
    code = cli.main(["compare", str(results), "-o", str(table)])
    out, err = capsys.readouterr()
    assert code == 2 and "Traceback" not in out + err
    first = _after_announce(err)
    assert first.startswith(f"error: {results}/") and all(w in first for w in words), first
    assert _layout(tmp_path) == before


# --- Python arguments: ValueError naming the key or path, before anything runs ---

def _sweep_out(tmp_path):
    return tmp_path / "out.nc"


PYTHON = [
    ("make_params('x')", lambda t: make_params("x"), ValueError, "params = 'x'"),
    ("make_params(5)", lambda t: make_params(5), ValueError, "params = 5"),
    ("make_params element", lambda t: make_params({"element_length": 5000.0}), ValueError,
     "params.element_length = 5000.0 m"),
    ("simulate params 'x'", lambda t: simulate("x"), ValueError, "params = 'x'"),
    ("simulate dt inf", lambda t: simulate({}, Solver(dt=float("inf"))), ValueError,
     "solver.dt = inf"),
    ("simulate t_end 1e7", lambda t: simulate({}, Solver(t_end=1e7), Output(stride=5)),
     ValueError, "solver.t_end = 10000000.0 s"),
    ("simulate stride -1", lambda t: simulate({}, Solver(t_end=0.1), Output(stride=-1)),
     ValueError, "output.stride = -1"),
    ("simulate dt above limit", lambda t: simulate({}, Solver(dt=0.01, t_end=0.1)), ValueError,
     "solver.dt = 0.01 s"),
    ("run_point t_end 'x'", lambda t: run_point(make_params({}), Solver(t_end="x")), ValueError,
     "solver.t_end = 'x'"),
    ("run_point dt True", lambda t: run_point(make_params({}), Solver(dt=True)), ValueError,
     "solver.dt = True"),
    ("run_case into a directory", lambda t: run_case(_case_file(t), t / "folder"), PathError,
     "{tmp}/folder: is a directory"),
    ("parse_sweep max_points", lambda t: parse_sweep(SWEEP, max_points=3), ValueError,
     "axes: the grid has 4 points"),
    ("load_sweep random bytes", lambda t: load_sweep(_bytes_file(t)), ValueError,
     "not a text file"),
    ("execute into a directory", lambda t: execute(parse_sweep(SWEEP), t / "folder",
                                                   quiet=True), PathError,
     "{tmp}/folder: is a directory"),
    ("execute t_end 1e7", lambda t: execute(parse_sweep(SWEEP.replace("t_end = 0.3",
                                                                      "t_end = 1e7")),
                                            _sweep_out(t), quiet=True), ValueError,
     "solver.t_end = 10000000.0 s"),
    ("execute scheduler gpu", lambda t: execute(parse_sweep(SWEEP), _sweep_out(t),
                                                scheduler="gpu", quiet=True), ValueError,
     "scheduler = 'gpu'"),
    ("check_study of a case", lambda t: paper.check_study(xr.Dataset(attrs={"title": "x"}),
                                                          "fig13", "f.nc"), ValueError,
     "f.nc: not the fig13 sweep"),
]


def _case_file(tmp_path):
    (tmp_path / "case.toml").write_text(CASE)
    return tmp_path / "case.toml"


def _bytes_file(tmp_path):
    (tmp_path / "r.toml").write_bytes(RANDOM)
    return tmp_path / "r.toml"


@pytest.mark.parametrize("call, kind, words", [r[1:] for r in PYTHON], ids=[r[0] for r in PYTHON])
def test_bad_python_arguments(call, kind, words, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "out.nc").write_bytes(OLD)
    (tmp_path / "folder").mkdir()
    with pytest.raises(kind) as err:
        call(tmp_path)
    first = str(err.value).splitlines()[0]
    assert words.replace("{tmp}", str(tmp_path)) in first, first
    assert (tmp_path / "out.nc").read_bytes() == OLD
    assert not (tmp_path / "out.nc.journal").exists()
    assert not list((tmp_path / "folder").iterdir())


def test_the_table_is_long_enough():
    assert len(ROWS) + len(PYTHON) + 6 >= 60
