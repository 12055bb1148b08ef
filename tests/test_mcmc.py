"""Greedy MCMC: reflection, projection, proposals and chains on cheap synthetic objectives."""

from functools import partial

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from handgrasp.errors import ParameterError
from handgrasp.mcmc import (
    Chain,
    Evaluation,
    accepts,
    centre_sigma,
    project_sum,
    propose_centres,
    propose_tensions,
    reflect,
    run_chain,
    tension_sigma,
)

finite = st.floats(-1e6, 1e6, allow_nan=False)


@given(st.lists(finite, min_size=1, max_size=8), st.floats(-50, 50), st.floats(1e-3, 100))
def test_reflect_stays_in_bounds(xs, low, width):
    high = low + width
    y = reflect(np.array(xs), low, high)
    assert np.all(y >= low) and np.all(y <= high)


@given(st.lists(st.floats(-1, 1), min_size=1, max_size=8))
def test_reflect_is_identity_inside(xs):
    x = np.array(xs)
    assert np.array_equal(reflect(x, -1.0, 1.0), x)


def test_reflect_matches_repeated_reflection():
    x = np.array([1.3, -1.25, 3.5, -4.7, 7.0])
    y = x.copy()
    for _ in range(20):  # the literal rule: mirror at the violated bound until inside
        y = np.where(y > 1, 2 - y, y)
        y = np.where(y < -1, -2 - y, y)
    assert np.allclose(reflect(x, -1, 1), y, atol=1e-12)
    assert reflect(np.array([1.1]), -1, 1)[0] == pytest.approx(0.9)


def test_reflect_bad_bounds():
    with pytest.raises(ParameterError):
        reflect([0.0], 1.0, 1.0)


@given(st.lists(st.floats(0, 500), min_size=2, max_size=10), st.floats(1, 1000))
def test_projection_preserves_sum(Fs, S):
    P = project_sum(np.array(Fs), S)
    assert P.sum() == pytest.approx(S, rel=1e-12, abs=1e-9)
    # orthogonal: the correction is along (1, ..., 1)
    d = np.array(Fs) - P
    assert np.allclose(d, d[0])


@settings(max_examples=60)
@given(st.integers(2, 9), st.integers(0, 2**32 - 1), st.sampled_from(["iterate", "reject"]),
       st.floats(0.001, 0.3))
def test_tension_proposal_sum_and_nonnegative(n, seed, how, frac):
    rng = np.random.default_rng(seed)
    S = 764.0
    F = rng.dirichlet(np.full(n, 0.3)) * S  # often close to the faces of the simplex
    for _ in range(5):
        P, valid = propose_tensions(F, rng, total=S, sigma=frac * S, nonnegativity=how)
        assert P.sum() == pytest.approx(S, rel=1e-12)
        if valid:
            assert np.all(P >= 0) and np.all(P <= S)
            F = P


def test_tension_proposal_bad_choice():
    with pytest.raises(ParameterError, match="nonnegativity"):
        propose_tensions(np.ones(3), np.random.default_rng(0), total=3.0, sigma=0.1, nonnegativity="clip")


def test_sigmas():
    assert centre_sigma(0.02) == pytest.approx(0.04)
    assert tension_sigma(764.0) == pytest.approx(15.28)
    assert tension_sigma(478.0) == pytest.approx(9.56)


def synthetic(x):
    """Smooth objective with a maximum at 0.3, plus a 'MIV' that fails far from the origin."""
    x = np.asarray(x)
    value = 10.0 - float(np.sum((x - 0.3) ** 2))
    miv = 3.5 - 2.0 * abs(float(x[0]))  # below the 2.89 floor when |x0| > 0.305
    return Evaluation(value, miv, 6.0)


def _chain(seed, n=120, floors=(2.89, 5.37), **kw):
    prop = partial(propose_centres, sigma=0.1)
    return run_chain(np.zeros(4), synthetic, prop, n, np.random.default_rng(seed), floors=floors, **kw)


def test_greedy_never_decreases_and_respects_floors():
    ch = _chain(1)
    assert np.all(np.diff(ch.value) >= 0)
    assert np.all(ch.miv_index >= 2.89)
    acc = ch.accepted[1:]
    assert acc.any() and not acc.all()
    # every accepted proposal improved and met the floors; every rejected one did not both
    for k in range(1, ch.n_iter + 1):
        if ch.accepted[k]:
            assert ch.value_proposal[k] > ch.value[k - 1] and ch.miv_index_proposal[k] >= 2.89
            assert np.array_equal(ch.state[k], ch.proposal[k])
        else:
            assert np.array_equal(ch.state[k], ch.state[k - 1])
            assert not (ch.value_proposal[k] > ch.value[k - 1] and ch.miv_index_proposal[k] >= 2.89)
    # the floor binds: x0 cannot pass 0.305 though the unconstrained optimum is at 0.3 (close)
    assert np.all(np.abs(ch.state[:, 0]) <= 0.305 + 1e-12)
    assert np.all(np.abs(ch.state) <= 1)


def test_floor_blocks_an_infeasible_improvement():
    # floor so high that nothing is feasible: nothing is ever accepted
    ch = _chain(2, n=30, floors=(100.0, 0.0))
    assert not ch.accepted[1:].any()
    assert np.all(ch.value == ch.value[0])


def test_same_seed_same_chain_and_different_seed_differs():
    a, b, c = _chain(7), _chain(7), _chain(8)
    assert a.to_frame().equals(b.to_frame())
    assert not np.array_equal(a.state, c.state)


def test_trace_round_trip_and_gain_fraction():
    ch = _chain(3)
    df = ch.to_frame(design=0, finger="index")
    assert list(df.columns[:3]) == ["design", "finger", "iteration"]
    back = Chain.from_frame(df)
    assert back.to_frame().equals(ch.to_frame())
    f = ch.fraction_of_gain(50)
    assert 0 <= f <= 1


def test_resume_from_checkpoint_is_bit_identical():
    saved = []
    full = _chain(11, checkpoint=saved.append, checkpoint_every=40)
    assert [s["iteration"] for s in saved] == [40, 80]
    import json  # checkpoints must survive JSON (NaNs stored as null)
    state = json.loads(json.dumps(saved[0], allow_nan=False))
    resumed = _chain(11 + 1000, resume=state)  # the seed is irrelevant: the rng state is restored
    assert resumed.to_frame().equals(full.to_frame())


def test_invalid_proposals_are_recorded_not_evaluated():
    calls = []

    def obj(x):
        calls.append(1)
        return synthetic(x)

    def never(x, rng):
        rng.normal()
        return x + 1.0, False

    ch = run_chain(np.zeros(2), obj, never, 5, np.random.default_rng(0))
    assert len(calls) == 1 and not ch.valid[1:].any() and np.isnan(ch.value_proposal[1:]).all()


def test_tension_chain_keeps_the_simplex():
    S = 478.0
    target = np.array([0.1, 0.5, 0.05, 0.35]) * S

    def obj(F):
        return Evaluation(-float(np.sum((F - target) ** 2)), 3.0, 6.0)

    prop = partial(propose_tensions, total=S, sigma=tension_sigma(S))
    ch = run_chain(np.full(4, S / 4), obj, prop, 150, np.random.default_rng(5))
    assert np.allclose(ch.state.sum(axis=1), S)
    assert np.all(ch.state >= 0)
    assert ch.value[-1] > ch.value[0]


def test_accepts_strict():
    cur = Evaluation(5.0, 3.0, 6.0)
    assert not accepts(Evaluation(5.0, 3.0, 6.0), cur, (2.89, 5.37))
    assert accepts(Evaluation(5.1, 2.89, 5.37), cur, (2.89, 5.37))
    assert not accepts(Evaluation(9.0, 3.0, 5.3), cur, (2.89, 5.37))


def test_two_tendon_demo_moves_towards_the_optimum():
    from handgrasp.tension_demo import two_tendon_demo, two_tendon_optimum

    chain, steps = two_tendon_demo(n_iter=40)
    opt = two_tendon_optimum()
    assert steps.shape == (40, 3, 2)
    assert np.allclose(steps[:, 2].sum(axis=1), 100.0)  # projected points are on the sum line
    assert np.array_equal(steps[chain.accepted[1:], 2], chain.state[1:][chain.accepted[1:]])
    assert abs(chain.final_state[0] - opt) < abs(chain.state[0, 0] - opt)


def test_round_off_does_not_cross_a_plateau():
    """On an exactly flat objective, round-off-sized 'gains' (1e-14 relative) are never accepted.

    Without the relative threshold the chain would follow the last bits of the engine's
    arithmetic; with it, a plateau keeps the start and a real gain is still taken.
    """
    cur = Evaluation(12.0, 3.0, 6.0)
    assert not accepts(Evaluation(12.0 * (1 + 1e-14), 3.0, 6.0), cur, (2.89, 5.37))
    assert accepts(Evaluation(12.0 * (1 + 1e-6), 3.0, 6.0), cur, (2.89, 5.37))
    assert accepts(Evaluation(12.0 * (1 + 1e-14), 3.0, 6.0), cur, (2.89, 5.37), min_gain=0.0)

    def plateau_objective(x):
        # flat up to round-off noise driven by the state itself
        return Evaluation(10.0 + 1e-13 * float(np.sin(1e3 * x[0])), 3.0, 6.0)

    chain = run_chain(np.zeros(3), plateau_objective, partial(propose_centres, sigma=0.04), 40,
                      np.random.default_rng(5), floors=(2.89, 5.37))
    assert not chain.accepted[1:].any()
    assert np.array_equal(chain.final_state, np.zeros(3))
