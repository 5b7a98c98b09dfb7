"""Whether an estimate's interval can be trusted, from the estimator's own runs.

An interval from a CoV is only as good as the CoV's own estimate: subset simulation's assumes
chains that move and levels that order the runs; importance sampling's assumes weights spread
over many runs. Where the runs show otherwise, the estimate is flagged unreliable, each reason a
sentence, and the command, its JSON and the report say so beside the number.

Subset simulation (Au and Beck 2001; Papaioannou et al. 2015, whose conditional sampling aims
at an acceptance rate near 0.44):

- each level's acceptance rate (proposals that stayed in the level), its chain correlation
  factor gamma_j, how many distinct runs seeded its chains, and the runs tied at its
  threshold;
- the CoV were the levels fully correlated (the sum of the levels' CoVs, Au and Beck's upper
  bound, from which the interval is drawn; the reported CoV takes them as independent);
- how many of the first level's runs the last level's failures descend from (their
  lineages: each chain inherits its seed's).

Flagged: a level whose chains accepted fewer than :data:`LOW_ACCEPTANCE` of their proposals (its
states are mostly copies of its seeds, and gamma_j is estimated from a few moves), or whose
chains started from fewer than :data:`FEW_SEEDS` distinct runs (chains that share a start are
correlated in a way gamma_j does not see), a level past the first whose chains all tie on a
plateau with nothing below (they may not have reached the level's other parts), or failures that
descend from fewer than :data:`FEW_LINEAGES` first-level runs (measured: on a margin that
another criterion sets, slowly varying in a direction the failure does not lie in, the levels
follow that criterion and the failures come from 1-4 lineages, with intervals that miss; on the
smooth analytic cases the lineages' 5th percentile is 7 at p = 1e-6 and 14 at p = 1e-4).

Importance sampling (cross-entropy):

- the effective sample size of the final weights, Kish's (sum w)^2 / sum w^2 over the last
  iteration's runs, and the largest weight's share of p;
- each iteration's quantile level, and the runs tied at it.

Flagged: an effective sample size below :data:`LOW_ESS` (the interval's normal approximation
needs many comparable weights), a single run carrying more than :data:`HEAVY_WEIGHT` of p, or
quantile levels that stopped advancing or were set on ties (more than :data:`TIED_SHARE` of the runs
the density is fitted to tied at the level: the importance density was then
fitted to runs the margin could not order: on a margin that is flat with a jump at the failure
boundary, the density it ends with is not the failure domain's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

# margins this close tie: the float rounding of runs that went alike, far below any
# criterion's resolution in its own unit (m, rad, gear changes)
TIE = 1e-12
LOW_ACCEPTANCE = 0.05  # fraction of a level's proposals accepted
FEW_SEEDS = 10  # distinct runs that seed a level's chains
FEW_LINEAGES = 5  # distinct first-level runs the last level's failures descend from
LOW_ESS = 30.0  # effective runs of an importance sample
HEAVY_WEIGHT = 0.1  # one run's share of p
TIED_SHARE = 0.5  # runs tied at a quantile level, as a share of the runs the density is fitted to


@dataclass(frozen=True)
class Diagnostics:
    """An estimate's diagnostics: named ``values`` (numbers, or one per level or iteration),
    the reasons it is ``unreliable`` (empty: none found) and ``notes`` (facts a reader needs
    that do not make the interval wrong)."""

    values: dict[str, Any] = field(default_factory=dict, hash=False)
    unreliable: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()

    def to_dict(self) -> dict:
        return {"reliable": not self.unreliable, "unreliable": list(self.unreliable),
                "notes": list(self.notes), **self.values}


def subset(acceptance: list[float], gamma: list[float], seeds: list[int],
           ties: list[tuple[int, int]], stuck: int | None, cov: float,
           cov_levels_correlated: float, n: int, lineages: int) -> Diagnostics:
    """Subset simulation's diagnostics from its levels (level 1 onwards for the chains'
    lists; ``ties`` as (level, runs tied); ``stuck`` the level with no run below its tie)."""
    bad, notes = [], []
    for j, a in enumerate(acceptance, start=1):
        if a < LOW_ACCEPTANCE:
            bad.append(f"level {j}: its chains accepted {a:.1%} of their proposals (below "
                       f"{LOW_ACCEPTANCE:.0%}), so its runs are mostly copies of their seeds")
    for j, k in enumerate(seeds, start=1):
        if k < FEW_SEEDS:
            bad.append(f"level {j}: its chains started from {k} distinct runs (below "
                       f"{FEW_SEEDS}), too few independent chains for its CoV")
    if stuck:  # past the first level: the chains' states, not independent runs, all tie
        bad.append(f"level {stuck}: every state of its chains ties on a plateau of the "
                   "margin, so its Monte Carlo answer rests on chains that could not leave "
                   "it (the level may hold other parts they never reached)")
    if 0 < lineages < FEW_LINEAGES and seeds:
        bad.append(f"the failures descend from {lineages} of the first level's runs (below "
                   f"{FEW_LINEAGES}): the estimate rests on that few independent starts, and "
                   "the levels may have followed a margin that does not lead to the failure")
    for j, t in ties:
        notes.append(f"level {j}: {t} of {n} runs tie at the margin's quantile (a flat "
                     "margin); the level was set below the tie")
    if stuck is not None:
        notes.append(f"level {stuck}: no run lies below the tie, so the estimate stops there "
                     "with that level's Monte Carlo answer")
    return Diagnostics({"acceptance": acceptance, "gamma": gamma, "seeds": seeds,
                        "ties": [list(t) for t in ties], "stuck_level": stuck,
                        "cov": cov, "cov_levels_correlated": cov_levels_correlated,
                        "lineages": lineages},
                       tuple(bad), tuple(notes))


def importance(weights, quantiles: list[float], ties: list[int], elite: int,
               n: int) -> Diagnostics:
    """Importance sampling's diagnostics: ``weights`` the last iteration's (p = their sum),
    ``quantiles`` each iteration's level (the ``elite``-th smallest of its ``n`` margins) and
    ``ties`` the runs tied at it."""
    total = float(sum(weights))
    square = float(sum(w * w for w in weights))
    ess = total * total / square if square > 0 else 0.0
    share = float(max(weights)) / total if total > 0 else math.nan
    bad = []
    if total > 0 and ess < LOW_ESS:
        bad.append(f"the final weights' effective sample size is {ess:.1f} runs (below "
                   f"{LOW_ESS:g})")
    if total > 0 and share > HEAVY_WEIGHT:
        bad.append(f"one run carries {share:.0%} of p (above {HEAVY_WEIGHT:.0%})")
    tied = [k for k, t in enumerate(ties) if t > TIED_SHARE * elite and quantiles[k] > 0]
    if tied:
        bad.append(f"iteration {tied[0]}: {ties[tied[0]]} of {n} runs tie at the quantile "
                   "level, so the importance density was fitted to runs the margin cannot "
                   "order (a flat margin); use subset simulation")
    stalled = [k for k in range(1, len(quantiles)) if quantiles[k] >= quantiles[k - 1] > 0]
    if stalled:
        bad.append(f"iteration {stalled[0]}: the quantile level did not advance "
                   f"({quantiles[stalled[0] - 1]:.4g} to {quantiles[stalled[0]]:.4g})")
    note = ("cross-entropy's interval holds only where the margin orders the runs all the "
            "way to the failure (smooth, one failure mode); on a parking margin, flat where "
            "another criterion binds, use subset simulation (--method auto)")
    return Diagnostics({"ess": ess, "max_weight_share": share, "quantiles": quantiles,
                        "ties": ties}, tuple(bad), (note,))
