"""The sweep journal's integrity check: a record of the right length whose bytes were damaged
(one flipped bit, as from a bad disk block) is never returned as a valid point."""
import numpy as np
import pytest

from cpd_sweep.sweep.store import Journal, PointRecord, read_journal


def point(index):
    """A finished point with distinct, recognisable numbers (3 summaries, 2 traces of 5)."""
    rng = np.random.default_rng(index)
    return PointRecord(index=index, status=0, message="", summary=rng.normal(size=3),
                       time=np.linspace(0.0, 0.4, 5), traces=rng.normal(size=(2, 5))
                       .astype(np.float32), dt=1e-4, n_steps=4000, n_nodes=11)


def same(a, b):
    return (a.index == b.index and a.status == b.status and a.message == b.message
            and np.array_equal(a.summary, b.summary) and np.array_equal(a.time, b.time)
            and np.array_equal(a.traces, b.traces) and a.dt == b.dt)


@pytest.mark.parametrize("where", ["summary", "middle", "last_byte"])
def test_a_flipped_byte_is_not_returned_as_a_valid_point(tmp_path, where):
    path = tmp_path / "run.nc.journal"
    j = Journal.create(path, {"sweep_sha256": "0" * 64, "n_points": 3})
    written, ends = {}, []
    for index in range(3):
        written[index] = point(index)
        j.add([written[index]])
        ends.append(path.stat().st_size)  # flushed at every add: the record ends here
    j.close()
    start, end = ends[0], ends[1]  # the second point's record, framing and payload
    summary_offset = end - (5 * 8 + 2 * 5 * 4) - 3 * 8  # its summary: before time and traces
    offset = {"summary": summary_offset + 5, "middle": (start + end) // 2,
              "last_byte": end - 1}[where]
    data = bytearray(path.read_bytes())
    data[offset] ^= 0x10
    path.write_bytes(bytes(data))
    points = read_journal(path).points
    assert 0 in points and same(points[0], written[0])  # the record before is intact
    assert 1 not in points, f"damaged record returned as valid ({where})"
    for index, got in points.items():
        assert same(got, written[index])
