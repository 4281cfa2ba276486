"""The fast path of the characteristic roots (docs/model.md, "Linear stability of steady
drilling": guesses without an eigenproblem, the proven count) against the collocation path,
and the proven count against an independent census of the roots."""
import numpy as np
import pytest

from cpd_sweep.config import merged_params
from cpd_sweep.model.linear import linear_model
from cpd_sweep.model.root_count import count_zeros
from cpd_sweep.model.roots import generator_matrix, newton, rightmost_roots, zeros_right_of

# unstable (`paper`: 2 roots in Re s > 0; `paper_stickslip`: 18, the leading one a 76 Hz axial
# mode), stable (`paper` at 140 rpm), and the hard and soft rock presets
POINTS = [("paper", {}, 2), ("paper_stickslip", {}, 18), ("paper", {"rotary_speed_rpm": 140.0}, 0),
          ("hard", {}, 10), ("soft", {"rotary_speed_rpm": 60.0}, None)]


@pytest.mark.parametrize("preset, overrides, unstable", POINTS)
def test_fast_path_gives_the_collocation_paths_roots_and_counts(preset, overrides, unstable):
    """The fast path (no eigenproblem: ``n_cheb`` 0) lists the same roots as the collocation
    path to 1e-10 relative, and counts the same zeros right of the same lines."""
    model = linear_model(merged_params(preset, overrides))
    fast = rightmost_roots(model, 6)
    full = rightmost_roots(model, 6, n_cheb=32)
    assert fast.n_cheb == 0 and full.n_cheb >= 32
    assert fast.roots.shape == full.roots.shape == (6,)
    assert np.all(np.abs(fast.roots - full.roots) <= 1e-10 * np.abs(full.roots))
    assert fast.unstable == full.unstable
    assert unstable is None or fast.unstable == unstable
    assert fast.checked_line == pytest.approx(full.checked_line, rel=1e-10, abs=1e-12)
    assert fast.checked_count == full.checked_count


def test_where_the_fast_guesses_miss_a_root_the_collocation_answers():
    """`paper_stickslip` at 60 rpm and half the feed: the fast guesses miss a root the count
    sees, so the collocation is run (here up to N = 128), and the answer is its answer."""
    model = linear_model(merged_params("paper_stickslip", {"rotary_speed_rpm": 60.0,
                                                          "feed_velocity": 1.11e-3}))
    fast = rightmost_roots(model, 6)
    full = rightmost_roots(model, 6, n_cheb=32)
    assert fast.n_cheb > 0
    assert np.array_equal(fast.roots, full.roots) and fast.unstable == full.unstable == 20


def census(model, n_cheb=128):
    """Every root the collocation at ``n_cheb`` resolves, polished (Im >= 0, distinct)."""
    lam = np.linalg.eigvals(generator_matrix(model, n_cheb))
    lam = lam[(lam.imag >= 0.0) & (np.abs(lam) * model.tau0 <= n_cheb)]
    with np.errstate(all="ignore"):  # guesses far left overflow and are dropped
        s = newton(model, lam)
    s = s[np.isfinite(s)]
    out = []
    for v in s[np.argsort(-s.real)]:
        if all(abs(v - u) > 1e-8 * abs(v) for u in out):
            out.append(v)
    return np.array(out)


@pytest.mark.parametrize("preset", ["paper_stickslip", "hard"])
def test_the_proven_count_is_the_census_of_the_collocation(preset):
    """Right of lines through the spectrum (0, halfway between roots, 1e-6 either side of a
    root), the count equals the number of roots an N = 128 collocation finds there."""
    model = linear_model(merged_params(preset, {}))
    roots = census(model)
    poles, residues = model.poles()
    lines = [0.0, 0.5 * (roots[2].real + roots[3].real), roots[4].real - 1e-6,
             roots[4].real + 1e-6, roots[10].real - 0.01]
    for line in lines:
        assert count_zeros(model, line, poles, residues) == zeros_right_of(roots, line), line
