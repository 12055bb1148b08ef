"""The two-tendon example of IJRR Fig. 5: the step-2 proposal, sub-step by sub-step, on one joint.

The functions of the real step 2 (:func:`handgrasp.mcmc.reflect`, :func:`handgrasp.mcmc.project_sum`,
:func:`handgrasp.mcmc.run_chain`) on a problem small enough to draw: two tendons, one joint, a
tension sum S. Every default is the scenario's ``tension_demo_*`` value (``params/paper.yaml``).
"""

from __future__ import annotations

import numpy as np

from . import config
from .mcmc import Chain, Evaluation, project_sum, reflect, run_chain

__all__ = ["two_tendon_demo", "two_tendon_optimum"]


def two_tendon_demo(
    *,
    total: float | None = None,
    arms_mm: tuple[float, float] | None = None,
    start: tuple[float, float] | None = None,
    sigma_fraction: float | None = None,
    n_iter: int | None = None,
    seed: int | None = None,
) -> tuple[Chain, np.ndarray]:
    """The step-2 chain on a two-tendon, one-joint example (IJRR Fig. 5), every sub-step recorded.

    The objective is a real two-tendon quantity: the largest joint torque the pair can exert in
    *both* directions, ``min(F_1 r^+, F_2 r^-)`` (N·m), with the flexor and extensor moment arms
    ``arms_mm`` (default the human MCP extremes, 13.2 and 7.77 mm). Its maximum on the sum line
    ``F_1 + F_2 = S`` is at ``F_1 = S r^- / (r^+ + r^-)``. No MIV floor applies.

    Every parameter left ``None`` is the scenario's value of the Fig. 5 page (``params/paper.yaml``):
    ``tension_demo_total``, ``tension_demo_flexor_arm_mm`` / ``tension_demo_extensor_arm_mm``,
    ``(tension_demo_start, 1 - tension_demo_start)``, ``tension_demo_sigma``,
    ``tension_demo_iterations`` and ``tension_demo_seed``.

    Parameters
    ----------
    total : float or None
        Tension sum S (N).
    arms_mm : (float, float) or None
        Flexor and extensor moment arms (mm).
    start : (float, float) or None
        Starting tensions as fractions of S (summing to 1).
    sigma_fraction : float or None
        Step size as a fraction of S (larger than the paper's 2 % so the steps are visible).
    n_iter : int or None
    seed : int or None

    Returns
    -------
    chain : Chain
        The chain (state dimension 2).
    steps : ndarray, shape (n_iter, 3, 2)
        For each iteration: the raw perturbed point, the point after reflection into
        ``[0, S]^2`` and after projection onto the sum line (= the chain's proposal).
    """
    P = config.PAPER
    total = float(P["tension_demo_total"]) if total is None else total
    arms_mm = _demo_arms() if arms_mm is None else arms_mm
    if start is None:
        f0 = float(P["tension_demo_start"])
        start = (f0, 1.0 - f0)
    sigma_fraction = float(P["tension_demo_sigma"]) if sigma_fraction is None else sigma_fraction
    n_iter = int(P["tension_demo_iterations"]) if n_iter is None else n_iter
    seed = int(P["tension_demo_seed"]) if seed is None else seed
    r = np.asarray(arms_mm, dtype=float) * 1e-3
    recorded: list[np.ndarray] = []

    def objective(F: np.ndarray) -> Evaluation:
        return Evaluation(float(min(F[0] * r[0], F[1] * r[1])), float("inf"), float("inf"))

    def propose(F: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, bool]:
        raw = F + rng.normal(0.0, sigma_fraction * total, size=2)
        refl = reflect(raw, 0.0, total)
        proj = project_sum(refl, total)
        recorded.append(np.vstack([raw, refl, proj]))
        return proj, bool(np.all(proj > 0))

    chain = run_chain(np.asarray(start, float) * total, objective, propose, n_iter,
                      np.random.default_rng(seed), floors=(-np.inf, -np.inf))
    return chain, np.array(recorded).reshape(n_iter, 3, 2)


def _demo_arms() -> tuple[float, float]:
    """The Fig. 5 example's flexor and extensor moment arms (mm), from the scenario."""
    return (float(config.PAPER["tension_demo_flexor_arm_mm"]), float(config.PAPER["tension_demo_extensor_arm_mm"]))


def two_tendon_optimum(total: float | None = None, arms_mm: tuple[float, float] | None = None) -> float:
    r"""F_1 (N) maximising ``min(F_1 r^+, F_2 r^-)`` on ``F_1 + F_2 = S`` (see :func:`two_tendon_demo`).

    ``None`` = the scenario's ``tension_demo_total`` and moment arms, as in :func:`two_tendon_demo`.

    Notes
    -----
    The minimum of an increasing and a decreasing function of :math:`F_1` peaks where they cross:

    .. math::

        F_1^* = \operatorname*{arg\,max}_{0 \le F_1 \le S} \min\big(F_1 r^+,\ (S - F_1) r^-\big)
              = \frac{S\, r^-}{r^+ + r^-}.
    """
    if total is None:
        total = float(config.PAPER["tension_demo_total"])
    rp, rm = (float(a) for a in (_demo_arms() if arms_mm is None else arms_mm))
    return float(total) * rm / (rp + rm)
