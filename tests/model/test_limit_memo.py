"""The memo of the stability limits (``stability.remembered_all``) shared by the threads of a
threads-scheduler sweep: two threads that need the same two keys at once solve one each, in
parallel, and no key twice; a waiter whose solver raised solves the key itself. No timing
is asserted (the threads meet at a barrier: a memo that solves a key twice, or that holds a
lock while solving, fails the counts or breaks the barrier)."""
import threading

from cpd_sweep.model import stability


def run_threads(target, n=2):
    errors = []

    def guarded(k):
        try:
            target(k)
        except Exception as exc:  # noqa: BLE001 (reported by the test)
            errors.append(exc)
    threads = [threading.Thread(target=guarded, args=(k,)) for k in range(n)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(30)
    return errors


def test_two_threads_solve_the_two_keys_in_parallel_and_none_twice():
    cache, lock, barrier = {}, threading.Lock(), threading.Barrier(2, timeout=10)
    solved, results = [], {}

    def compute(x):
        solved.append((x, threading.get_ident()))
        barrier.wait()  # both threads are solving at once: one key each
        return 10.0 * x

    def point(k):
        results[k] = stability.remembered_all(cache, lock, 8, [(1.0,), (2.0,)], compute)

    assert run_threads(point) == []
    assert sorted(x for x, _ in solved) == [1.0, 2.0]  # each key once
    assert len({who for _, who in solved}) == 2  # by different threads
    assert results[0] == results[1] == [10.0, 20.0]
    assert stability.remembered_all(cache, lock, 8, [(2.0,)], compute) == [20.0]  # memo
    assert len(solved) == 2


class Watched(dict):
    """``stability._SOLVING`` that tells when a thread finds a key busy (and will wait)."""

    def __init__(self, found_busy):
        super().__init__()
        self.found_busy = found_busy

    def get(self, key, default=None):
        value = super().get(key, default)
        if value is not None:
            self.found_busy.set()
        return value


def test_a_waiter_solves_the_key_itself_when_the_solver_raised(monkeypatch):
    cache, lock = {}, threading.Lock()
    entered, waiting, calls, out = threading.Event(), threading.Event(), [], {}
    monkeypatch.setattr(stability, "_SOLVING", Watched(waiting))

    def compute(x):
        calls.append(x)
        if len(calls) == 1:  # the first solver: fails once the other thread waits for it
            entered.set()
            assert waiting.wait(10)
            raise RuntimeError("eig did not converge")
        return 3.0 * x

    def point(k):
        if k == 1:
            entered.wait(10)
        out[k] = stability.remembered_all(cache, lock, 8, [(5.0,)], compute)

    errors = run_threads(point)
    assert [type(e) for e in errors] == [RuntimeError]
    assert out == {1: [15.0]} and calls == [5.0, 5.0]
    assert list(cache.values()) == [15.0] and stability._SOLVING == {}
