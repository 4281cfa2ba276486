"""What the command line says while it works: a sweep's or a case's first line before the
imports, a case's progress over simulated time, ``--version``, and the help of the commands."""
import pytest
import xarray as xr
from sweep.test_sweep_files import TINY as SWEEP
from test_io_cli import TINY as CASE

from cpd_sweep import __version__, cli


def test_a_case_reports_its_simulated_time_and_writes_its_command(tmp_path, capsys):
    f, out = tmp_path / "tiny.toml", tmp_path / "tiny.nc"
    f.write_text(CASE)
    assert cli.main([str(f), "-o", str(out)]) == 0
    lines = capsys.readouterr().err.splitlines()
    assert lines[0] == f"tiny: reading {f}, then loading the kernel (compiled on first use, " \
                       "about a minute) ..."
    assert any(line.startswith("tiny: t = 0.5 of 0.5 s simulated, ") for line in lines)
    with xr.open_dataset(out) as ds:
        assert ds.attrs["history"].endswith(f": cpd-sweep {f} -o {out}")


def test_a_quiet_case_prints_only_its_result_line(tmp_path, capsys):
    f = tmp_path / "tiny.toml"
    f.write_text(CASE)
    assert cli.main([str(f), "-o", str(tmp_path / "tiny.nc"), "-q"]) == 0
    assert capsys.readouterr().err.count("\n") == 1


def test_a_sweep_says_what_it_does_before_its_first_point(tmp_path, capsys):
    f = tmp_path / "tiny.toml"
    f.write_text(SWEEP)
    assert cli.main(["sweep", str(f), "-o", str(tmp_path / "tiny.nc")]) == 0
    lines = capsys.readouterr().err.splitlines()
    assert lines[0].startswith(f"tiny: reading {f}, then starting the workers")
    assert lines[1].startswith("tiny: 4 points to compute (0 on disk); running in this process")
    assert lines[2].startswith("tiny: ") and "points/s" in lines[-2]


def test_version_and_the_installed_command_in_the_usage(capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.strip() == f"cpd-sweep {__version__}"
    with pytest.raises(SystemExit):
        cli.main(["sweep", "--help"])
    text = capsys.readouterr().out
    assert text.startswith("usage: cpd-sweep sweep") and "[case]" not in text


def test_calibrate_help_names_the_shipped_calibration_files(capsys):
    from pathlib import Path
    with pytest.raises(SystemExit):
        cli.main(["calibrate", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    root = Path(__file__).resolve().parents[1]
    for name in ("paper_steady.toml", "paper_steady_long.toml", "paper_rest.toml"):
        assert name in text and (root / "sweeps" / "calibration" / name).is_file()


def test_sweep_and_run_progress_share_one_pacing(monkeypatch):
    # sweep.pacing: a line at most every 2 s (0.2 s on a terminal, rewritten in place), the
    # last always; a fake clock ticking 0.7 s per reading
    import io
    import itertools
    import time
    from types import SimpleNamespace

    from cpd_sweep.cli.runs import RunProgress
    from cpd_sweep.sweep.schedule import Progress

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    clock = itertools.count(0.0, 0.7)
    monkeypatch.setattr(time, "perf_counter", lambda: next(clock))
    sweep = Progress("sw", 10, 2, 1, False, io.StringIO())
    sweep.begin()
    for k in range(8):
        sweep.update([SimpleNamespace(status=k % 3)])
    assert sweep.stream.getvalue() == (
        "sw: 5/10 points, 1.43 points/s, ETA 3.5 s, 3 failed\n"
        "sw: 8/10 points, 1.43 points/s, ETA 1.4 s, 5 failed\n"
        "sw: 10/10 points, 1.43 points/s, ETA 0 s, 6 failed\n")
    run = RunProgress("run", Terminal())
    for t in (0.0, 0.5, 5.0):
        run(t, 5.0)
    run.close()
    assert run.stream.getvalue() == ("\rrun: t = 0 of 5 s simulated, 0 s/s, ETA ?"
                                     "\rrun: t = 0.5 of 5 s simulated, 0.357 s/s, ETA 13 s"
                                     "\rrun: t = 5 of 5 s simulated, 2.38 s/s, ETA 0 s\n")
