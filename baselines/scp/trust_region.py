"""Trust-region weight update of the PTR engine: a ratio test on the penalised merit.

Algorithm 1 of the thesis keeps w_tr of (2.116) fixed. On hard instances (large slews about
non-principal axes) the iterates can then settle into a 2-cycle: each subproblem predicts a
reduction that the nonlinear dynamics do not deliver (a wheel's switch point hops one node
back and forth), and PTR stops at N_max. The standard remedy, from SCvx (Mao, Szmuk and
Açıkmeşe 2016; Malyuta et al. 2022, Sec. 4), is to compare the actual with the predicted
reduction of the penalised cost and to stiffen the trust region when the linearisation
over-promises. Here it is applied to PTR's penalised (soft) trust region:

    merit       φ(z) = J_obj(z) + w_vc ||d(z)||_1,   d the multiple-shooting defect of z
                (node k propagated over its interval with the FOH input, minus node k+1,
                scaled units: exactly what the next FOH discretisation computes anyway)
    predicted   Δ_pred = φ(z_ref) - (J_obj(z) + w_vc ||ν||_1)   (the convex model at z)
    actual      Δ_act  = φ(z_ref) - φ(z)
    ratio       r = Δ_act / Δ_pred

    r < GROW_BELOW         w_tr <- FACTOR w_tr
    r > SHRINK_ABOVE       w_tr <- max(w_tr / FACTOR, w_tr,nominal)
    otherwise              w_tr unchanged

with w_tr capped at ``max_factor`` times the nominal weight. Every step is accepted, as in
PTR: the exact-penalty merit with w_vc = 1e5 is dominated by the second-order defect of
early, far-from-feasible steps, and rejecting those (SCvx's rule) stalled a double
integrator that Algorithm 1 solves in 10 iterations (measured: 20 iterations, t_f 19 % off).
The ratio is judged only from the second iteration on (the guess' J_obj is not known) and
only when Δ_pred exceeds ``PREDICTION_FLOOR`` (ε_vc + ε_tr). The nominal weight is the floor,
so while the model predicts well (r >= 0.25) the iterates are exactly Algorithm 1's.

Where it does not fit: on the orbit raise (Sec. 4.2, J2 and drag) the subproblem buys a
lower σ with virtual control that stays below ε_vc; the actual merit then rises while the
model predicts a fall, the ratios stay negative, w_tr climbs to its cap and the iterates
creep (40 iterations, not converged, against 7 with w_tr fixed). The rule is therefore
opt-in (``PTRSettings.trust_region_update``), chosen by the problems it helps (the slew).

Convergence test. (2.141) asks J_tr = w_tr ||Δz||² <= ε_tr. With a stiffened w_tr a small
step says less: for a locally linear model with gradient g the step is g / (2 w_tr), so
J_tr = ||g||² / (4 w_tr) falls as w_tr grows and the test could pass while the cost is still
falling ("creeping"). The engine therefore tests the step the nominal trust region would
have taken, J_tr,test = (w_tr / w_tr,nominal) · w_tr ||Δz||² = ||g||² / (4 w_tr,nominal), which
equals (2.141) whenever w_tr is nominal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["FACTOR", "GROW_BELOW", "SHRINK_ABOVE", "TrustRegionState", "merit"]

GROW_BELOW = 0.25
SHRINK_ABOVE = 0.7
FACTOR = 2.0
#: Δ_pred below this multiple of ε_vc + ε_tr is not judged: the convergence test (2.141)
#: already ignores changes of that size, and there the actual reduction is dominated by the
#: solver's residual in ν (measured on the LEO phasing OCP: Δ_pred ~ 1e-5 with ratios
#: flipping sign from one iteration to the next, which stiffened w_tr to its cap).
PREDICTION_FLOOR = 10.0


def merit(j_obj: float, w_vc: float, defect_bar: np.ndarray) -> float:
    """φ = J_obj + w_vc ||d̄||_1 with d̄ the scaled multiple-shooting defect (K-1, nx)."""
    return float(j_obj + w_vc * np.sum(np.abs(defect_bar)))


@dataclass
class TrustRegionState:
    """The current weight w_tr and the rule that updates it.

    Attributes:
        nominal: w_tr of the settings (floor of the weight) [-].
        adaptive: False keeps w_tr fixed (Algorithm 1 as in the thesis).
        max_factor: cap of w_tr / nominal.
        tolerance: ε_vc + ε_tr of the convergence test (sets the prediction floor).
        weight: the current w_tr.
        last_ratio: the last computed ratio r (NaN if none was computed).
    """

    nominal: float
    adaptive: bool
    max_factor: float
    tolerance: float = 0.0
    weight: float = float("nan")
    last_ratio: float = float("nan")

    def __post_init__(self) -> None:
        self.weight = self.nominal

    def test_value(self, step_squared: float) -> float:
        """J_tr,test of the module docstring for a step with ||Δz||² = ``step_squared``."""
        return (self.weight / self.nominal) * self.weight * step_squared

    def update(self, merit_ref: float | None, model_value: float, merit_new: float) -> None:
        """Update the weight from the ratio test of the step z_ref -> z (module docstring)."""
        self.last_ratio = float("nan")
        if not self.adaptive or merit_ref is None:
            return
        predicted = merit_ref - model_value
        if not predicted > PREDICTION_FLOOR * self.tolerance:
            return
        ratio = (merit_ref - merit_new) / predicted
        self.last_ratio = float(ratio)
        cap = self.max_factor * self.nominal
        if ratio < GROW_BELOW:
            self.weight = min(self.weight * FACTOR, cap)
        elif ratio > SHRINK_ABOVE:
            self.weight = max(self.weight / FACTOR, self.nominal)
