"""Lockstep chains and batched force sets give the results of the one-at-a-time paths.

The study advances all chains of a stage together and scores each iteration's proposals in one
batch call (:func:`handgrasp.mcmc.run_chains`, :mod:`handgrasp.study.chains`), and builds many
finger force sets at once (:func:`handgrasp.forceset.forcesets_from_basis`). These tests compare
both with the independent per-chain, per-finger paths (:func:`handgrasp.mcmc.run_chain` with one
:func:`handgrasp.grasp_quality` call per proposal, :meth:`ForceSet.from_basis` per finger).
"""

from __future__ import annotations

from functools import partial

import numpy as np
import pytest

from handgrasp import config, mcmc, montecarlo, robot, structure, study
from handgrasp.errors import ParameterError
from handgrasp.forceset import ForceSet, forcesets_from_basis
from handgrasp.quality import grasp_quality
from handgrasp.settings import hand_geometry
from handgrasp.study import chains
from handgrasp.study.schema import FINGER_CODE, STREAMS

TEST = config.load("test")


# ------------------------------------------------------------------------------ run_chains


def _reference_chain(x0, objective, propose, n_iter, rng, floors, min_gain=1e-9):
    """The greedy chain written out plainly (IJRR §2.3), independent of the lockstep code.

    Returns (proposals, states, proposal values, state values, accepted, valid) arrays.
    """
    x = np.asarray(x0, float)
    cur = objective(x)
    props, states, pv, sv, acc, val = [x], [x], [cur.value], [cur.value], [True], [True]
    for _ in range(n_iter):
        prop, valid = propose(x, rng)
        prop = np.asarray(prop, float)
        ok = False
        cand = None
        if valid:
            cand = objective(prop)
            ok = (cand.value > cur.value + min_gain * abs(cur.value) and cand.miv_index >= floors[0]
                  and cand.miv_thumb >= floors[1])
        if ok:
            x, cur = prop, cand
        props.append(prop)
        states.append(x)
        pv.append(cand.value if valid else np.nan)
        sv.append(cur.value)
        acc.append(ok)
        val.append(valid)
    return tuple(np.array(a) for a in (props, states, pv, sv, acc, val))


def _assert_chain(chain, ref, rtol=0.0):
    props, states, pv, sv, acc, val = ref
    np.testing.assert_array_equal(chain.accepted, acc)  # every decision the same
    np.testing.assert_array_equal(chain.valid, val)
    for got, want in ((chain.proposal, props), (chain.state, states), (chain.value_proposal, pv), (chain.value, sv)):
        if rtol:
            np.testing.assert_allclose(got, want, rtol=rtol, atol=0)
        else:
            np.testing.assert_array_equal(got, want)


def _toy(k: int, x: np.ndarray) -> mcmc.Evaluation:
    # a chain-specific concave objective with plateaus below the floors, MIVs that move with x
    v = -float(np.sum((x - 0.3 * (k + 1)) ** 2))
    return mcmc.Evaluation(v, 3.0 + float(x[0]), 6.0 - float(x[-1]))


def _specs(n: int, seed: int = 7) -> list[mcmc.ChainSpec]:
    out = []
    for k in range(n):
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(k,)))
        out.append(mcmc.ChainSpec(np.zeros(3 + k % 2), partial(mcmc.propose_centres, sigma=0.2), 20 + 7 * k, rng))
    return out


def test_lockstep_chains_equal_lone_chains_bit_for_bit():
    specs = _specs(4)
    together = mcmc.run_chains(specs, lambda states: [_toy(k, x) for k, x in states], floors=(2.5, 5.5))
    for k, chain in enumerate(together):
        rng = np.random.default_rng(np.random.SeedSequence(7, spawn_key=(k,)))
        ref = _reference_chain(np.zeros(3 + k % 2), partial(_toy, k), partial(mcmc.propose_centres, sigma=0.2),
                               20 + 7 * k, rng, floors=(2.5, 5.5))
        assert chain.n_iter == 20 + 7 * k
        _assert_chain(chain, ref)
        # and run_chain, the one-member lockstep run
        rng = np.random.default_rng(np.random.SeedSequence(7, spawn_key=(k,)))
        alone = mcmc.run_chain(np.zeros(3 + k % 2), partial(_toy, k), partial(mcmc.propose_centres, sigma=0.2),
                               20 + 7 * k, rng, floors=(2.5, 5.5))
        _assert_chain(alone, ref)
    assert any(c.accepted[1:].any() for c in together) and not all(c.accepted[1:].all() for c in together)


def test_one_batch_call_per_iteration():
    calls = []

    def objective(states):
        calls.append(len(states))
        return [_toy(k, x) for k, x in states]

    mcmc.run_chains(_specs(3), objective)
    # the starts, then one call per iteration of the longest chain (20, 27, 34 iterations)
    assert len(calls) == 1 + 34 and calls[0] == 3 and calls[1] == 3 and calls[-1] == 1


def test_group_checkpoint_resumes_every_chain_bit_identically():
    saved = []
    full = mcmc.run_chains(_specs(3), lambda s: [_toy(k, x) for k, x in s], checkpoint=saved.append,
                           checkpoint_every=10)
    assert [len(g) for g in saved] == [3, 3, 3]  # iterations 10, 20, 30 of the longest (34) chain
    assert [c["iteration"] for c in saved[1]] == [20, 20, 20]  # chain 0 (20 iterations) saved finished
    specs = [mcmc.ChainSpec(s.x0, s.propose, s.n_iter, s.rng, resume=saved[1][k]) for k, s in enumerate(_specs(3))]
    resumed = mcmc.run_chains(specs, lambda s: [_toy(k, x) for k, x in s])
    for a, b in zip(full, resumed):
        np.testing.assert_array_equal(a.state, b.state)
        np.testing.assert_array_equal(a.value, b.value)


def test_bad_chain_length_is_named():
    spec = _specs(1)[0]
    with pytest.raises(ParameterError, match="n_iter"):
        mcmc.run_chains([mcmc.ChainSpec(spec.x0, spec.propose, 2.5, spec.rng)], lambda s: [])


# ------------------------------------------------------------------------------ batched force sets


def _random_fingers(n: int, seed: int = 3, spread: float = 0.15):
    rng = np.random.default_rng(seed)
    post = hand_geometry(TEST)
    out = []
    for k in range(n):
        finger = ("index", "thumb")[k % 2]
        N = robot.N_JOINTS[finger]
        T = structure.template_from_termination(TEST.terminations()[finger][structure.CLASSES[k % 4]], N)
        signs, _ = montecarlo.draw_admissible(T, rng)
        d = robot.FingerDesign.equal_tensions(finger, signs, total=TEST[f"tension_sum_{finger}"])
        d = d.replace(centres=np.clip(rng.normal(0.0, spread, N), -1, 1))
        out.append((finger, d, post[f"{finger}_posture"], post[f"{finger}_contact"]))
    return out


@pytest.mark.parametrize("spread", [0.1, 1.0])  # near the centre, and far out (many degenerate sets)
def test_batched_force_sets_are_the_single_ones_bit_for_bit(spread):
    fingers = _random_fingers(60, spread=spread)
    for finger in ("index", "thumb"):
        mine = [f for f in fingers if f[0] == finger]
        post, contact = mine[0][2], mine[0][3]
        many = robot.finger_forcesets([d for _, d, _, _ in mine], posture=post, contact=contact)
        for (_, d, _, _), b in zip(mine, many):
            a = robot.finger_forceset(d, posture=post, contact=contact)
            assert a.miv == b.miv and a.degenerate == b.degenerate
            np.testing.assert_array_equal(a.normals, b.normals)
            np.testing.assert_array_equal(a.offsets, b.offsets)
            np.testing.assert_array_equal(a.constraints, b.constraints)
            assert (a.interior_point is None) == (b.interior_point is None)


@pytest.mark.parametrize("diameters", [[10.0, 10.0], [10.0, -1.0, 8.0, 7.0], [10.0, np.nan, 8.0, 7.0]])
def test_batched_force_sets_name_bad_diameters_as_the_single_path_does(diameters):
    (_, d, post, contact), = [f for f in _random_fingers(2, spread=0.1) if f[0] == "index"]
    with pytest.raises(ParameterError) as single:
        robot.finger_forceset(d, posture=post, contact=contact, diameters_mm=diameters)
    with pytest.raises(ParameterError) as many:
        robot.finger_forcesets([d, d], posture=post, contact=contact, diameters_mm=diameters)
    assert str(many.value) == str(single.value)


def test_batched_force_sets_fall_back_for_flat_and_bad_input():
    A = np.array([[1.0, -1.0, 0.0, 0.0], [0.0, 0.0, 1.0, -1.0], [0.0, 0.0, 0.0, 0.0]])  # flat: z = 0
    C = np.array([[1.0, 1.0, 1.0, 1.0]])
    (flat,) = forcesets_from_basis([A], [C])
    ref = ForceSet.from_basis(A, C)
    assert flat.degenerate == ref.degenerate and flat.degenerate.startswith("empty interior")
    with pytest.raises(ParameterError, match="finite"):
        forcesets_from_basis([A * np.nan], [C])
    with pytest.raises(ParameterError, match="same length"):
        forcesets_from_basis([A], [])

    # forces outside the engine's exact range are refused by name in a batch too, where they are
    fs = robot.finger_forceset(robot.intuitive_2n("index"))  # full-dimensional: the batched path's own case
    ok, Cok = np.array(fs.A), np.array(fs.C)
    for scale in (1e-44, 1e39):  # the largest tendon force of this finger is ~20 N
        with pytest.raises(ParameterError) as single:
            ForceSet.from_basis(ok * scale, Cok)
        with pytest.raises(ParameterError) as many:
            forcesets_from_basis([ok, ok * scale, ok], [Cok, Cok, Cok])
        assert "outside the range the engine computes exactly" in str(single.value)
        assert str(many.value) == str(single.value)


def test_fast_replace_validates_the_changed_field():
    d = robot.intuitive_2n("index")
    e = d.replace(centres=[0.1, -0.2, 0.0, 0.3])
    assert e.signs is d.signs and not e.centres.flags.writeable
    np.testing.assert_array_equal(e.centres, [0.1, -0.2, 0.0, 0.3])
    with pytest.raises(ParameterError, match=r"in \[-1, 1\]"):
        d.replace(centres=[0.0, 0.0, 0.0, 1.5])
    with pytest.raises(ParameterError, match="> 0"):
        d.replace(tensions=np.r_[-1.0, d.tensions[1:]])


# ------------------------------------------------------------------------------ the study's chains


def _per_chain_step(cfg, hands, field, stage):
    """Steps 1/2 the one-at-a-time way: one run_chain per finger, one grasp_quality call per proposal."""
    post, model = chains.geometry(cfg), chains.grasp(cfg)
    n_iter = cfg["n_iter_centres"] if field == "centres" else cfg["n_iter_tensions"]
    out = []
    for h in hands:
        hand = {k: {**h[k]} for k in ("index", "thumb")}
        for finger in cfg["finger_order"].split(","):
            other = "thumb" if finger == "index" else "index"
            other_fs = robot.finger_forceset(chains.finger_design(hand, other), posture=post[f"{other}_posture"],
                                             contact=post[f"{other}_contact"])
            moving = chains.finger_design(hand, finger)

            def objective(x, finger=finger, moving=moving, other_fs=other_fs):
                fs = robot.finger_forceset(moving.replace(**{field: x}), posture=post[f"{finger}_posture"],
                                           contact=post[f"{finger}_contact"])
                fi, ft = (fs, other_fs) if finger == "index" else (other_fs, fs)
                return mcmc.Evaluation(float(grasp_quality(fi, ft, model).value), float(fi.miv), float(ft.miv))

            rng = np.random.default_rng(np.random.SeedSequence(cfg["seed"], spawn_key=(
                STREAMS[stage], h["design"], FINGER_CODE[finger])))
            ref = _reference_chain(np.asarray(hand[finger][field], float), objective,
                                   chains._proposal(field, hand, finger, cfg), n_iter, rng,
                                   floors=config.floors_of(cfg), min_gain=cfg["min_relative_gain"])
            hand[finger] = {**hand[finger], field: [float(v) for v in ref[1][-1]]}
            out.append((h["design"], finger, ref))
    return out


@pytest.mark.slow
def test_study_chains_equal_the_per_chain_path(tmp_path):
    cfg = dict(TEST)
    root = study.run_study(TEST, out=tmp_path / "s", workers=1, progress=False, log=None, stages=["step2"])
    sel = study.load_stage("crossover", TEST, out=root)["selected"]
    s1 = study.load_stage("step1", TEST, out=root)
    s2 = study.load_stage("step2", TEST, out=root)
    for stage, field, hands, got in (("step1", "centres", chains.hand_from_selected(sel, cfg), s1),
                                     ("step2", "tensions", list(s1["designs"]), s2)):
        table = got["chains"]
        for design, finger, ref in _per_chain_step(cfg, hands, field, stage):
            rows = table[(table["design"] == design) & (table["finger"] == finger)]
            mine = mcmc.Chain.from_frame(rows.dropna(axis=1, how="all"))  # the other finger's extra columns
            _assert_chain(mine, ref, rtol=1e-12)  # batch against per-pair grasp quality: round-off only


def test_lockstep_groups_depend_on_the_count_alone():
    sizes = {n: [len(g) for g in chains.lockstep_groups(list(range(n)), size=16)] for n in (0, 1, 10, 16, 17, 21, 90)}
    assert sizes == {0: [], 1: [1], 10: [10], 16: [16], 17: [8, 9], 21: [10, 11], 90: [15] * 6}
    assert [x for g in chains.lockstep_groups(list(range(21)), size=16) for x in g] == list(range(21))


@pytest.mark.parametrize("null_test", ["lp", "svd"])
def test_batched_admissible_draws_are_the_single_ones(null_test):
    terms = TEST.terminations()
    templates, seeds = [], []
    for k in range(24):
        finger, cls = ("index", "thumb")[k % 2], structure.CLASSES[(k // 2) % 4]
        templates.append(structure.template_from_termination(terms[finger][cls], robot.N_JOINTS[finger]))
        seeds.append(np.random.SeedSequence(5, spawn_key=(k,)))
    many = montecarlo.draw_admissible_many(templates, [np.random.default_rng(s) for s in seeds], null_test=null_test)
    for T, ss, (signs, n) in zip(templates, seeds, many):
        ref, n_ref = montecarlo.draw_admissible(T, np.random.default_rng(ss), null_test=null_test)
        np.testing.assert_array_equal(signs, ref)
        assert n == n_ref
    assert max(n for _, n in many) > 64  # some pair needed more than one block


def test_batched_admissible_draws_give_up_like_the_single_one():
    T = np.array([[1, 0, 0], [0, 1, 1]])  # row 0 can never have both signs
    with pytest.raises(ParameterError, match="no admissible fill .* in 100 draws"):
        montecarlo.draw_admissible_many([T], [np.random.default_rng(0)], max_draws=100)
    with pytest.raises(ParameterError, match="same length"):
        montecarlo.draw_admissible_many([T], [])
