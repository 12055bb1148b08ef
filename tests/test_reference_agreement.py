"""Fast path versus the slow 6-D Qhull oracle (handgrasp.reference).

The oracle shares only the friction pyramid and the contact/grasp-map formulas with the fast path;
the FFS comes from slice-vertex enumeration (not HPSM) and the GWS from one 6-D hull of all pairwise
vertex sums (not the fibre-sum decomposition). Cases use fixed seeds and small tendon counts and
cone_sides <= 6 so that the oracle stays around 0.1-1 s per case.

Skip policy: a case whose oracle needed a Qhull fallback (Q12 or QJ, which can cost 1e-6-1e-4
accuracy) is checked only to 1e-5 and counted; the test fails if more than MAX_FALLBACKS of the
cases needed one.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from forcesets import human_bases

from handgrasp.forceset import ForceSet
from handgrasp.quality import grasp_quality
from handgrasp.settings import GraspModel

N_CASES = 50
MAX_FALLBACKS = 5
RTOL = 1e-9

pytestmark = pytest.mark.slow  # the 6-D Qhull oracle: tens of seconds



def random_forceset(rng, m, k):
    """Random Gaussian generators (N) with a random k-row slice, origin interior."""
    while True:
        A = rng.normal(size=(3, m)) * rng.uniform(3, 30)
        C = rng.normal(size=(k, m)) if k else None
        fs = ForceSet.from_basis(A, C)
        if fs.miv > 1e-2:
            return fs


def random_cases():
    rng = np.random.default_rng(20130504)
    for _ in range(N_CASES):
        ki, kt = rng.integers(0, 3), rng.integers(0, 3)
        # 5-7 tendons (the slice rows cost one tendon each) and K = 3..6 keep the oracle fast.
        index = random_forceset(rng, 5 + ki + int(rng.integers(0, 2)) * (ki == 0), ki)
        thumb = random_forceset(rng, 5 + kt + int(rng.integers(0, 2)) * (kt == 0), kt)
        opts = GraspModel.of(mu=float(rng.uniform(0.3, 1.0)), torsion_ratio=float(rng.uniform(3, 12)),
                             cone_sides=int(rng.integers(3, 7)),
                             cone=str(rng.choice(["inscribed", "circumscribed"])),
                             ball_radius=float(rng.choice([0.02, 0.03, 0.05])))
        yield index, thumb, opts


def _rel(a, b):
    return abs(a - b) / max(abs(b), 1e-300)


def _compare(index, thumb, opts):
    fast = grasp_quality(index, thumb, opts, method="fast")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ref = grasp_quality(index, thumb, opts, method="reference")
    assert fast.degenerate is None and ref.degenerate is None
    fallback = ref.qhull_options != "Qx Qt"
    # a fallback is never silent: recorded in the result and warned about
    assert fallback == any("fell back" in str(w.message) for w in caught)
    errs = (_rel(fast.ball_radius, ref.ball_radius),
            _rel(fast.characteristic_length, ref.characteristic_length),
            _rel(fast.value, ref.value))
    return errs, fallback, fast, ref


def test_fast_matches_reference_on_random_pairs():
    worst, fallbacks, n = np.zeros(3), 0, 0
    for index, thumb, opts in random_cases():
        errs, fallback, fast, ref = _compare(index, thumb, opts)
        n += 1
        if fallback:
            fallbacks += 1
            assert max(errs) <= 1e-5, (opts, errs, ref.qhull_options)
            continue
        assert max(errs) <= RTOL, (opts, errs)
        worst = np.maximum(worst, errs)
    assert n == N_CASES
    assert fallbacks <= MAX_FALLBACKS, f"{fallbacks} of {n} reference hulls needed a fallback"
    print(f"\nmax relative error over {n - fallbacks} cases (r_ball, CL, GQ): {worst}; "
          f"fallbacks: {fallbacks}")


def test_fast_matches_reference_on_the_human_hand():
    """~45 s: the oracle builds a 6-D hull of ~7 000 pair sums."""
    Bi, Bt = human_bases()
    index, thumb = ForceSet.from_basis(Bi[:3], Bi[3:]), ForceSet.from_basis(Bt)
    errs, fallback, fast, ref = _compare(index, thumb, GraspModel.of(cone_sides=8))
    if fallback:
        pytest.fail(f"human reference needed a Qhull fallback ({ref.qhull_options})")
    assert max(errs) <= RTOL, errs
    assert ref.ball_radius == pytest.approx(4.4861, abs=5e-5)
    assert ref.characteristic_length == pytest.approx(18.5612, abs=5e-5)
