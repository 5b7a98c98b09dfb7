"""What the MPC did beyond solving over a run: soft-bound slack, clamped outputs, fallbacks."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class SolveStats:
    """What the MPC did beyond solving, over a run (reset with the controller).

    ``slack_steps`` / ``slack_max``: steps whose solution used the soft bounds' slack eps, and
    its largest value (in the units of the bound it relaxes); ``clamps`` / ``clamp_max``: steps
    whose output broke a hard limit (|v| <= v_max, |delta| <= delta_max) and was clamped, and
    the largest excess (m/s or rad); ``fallbacks``: steps the solver failed on, where the
    shifted previous plan was used instead."""

    steps: int = 0
    slack_steps: int = 0
    slack_max: float = 0.0
    clamps: int = 0
    clamp_max: float = 0.0
    fallbacks: int = 0

    def merge(self, other: SolveStats) -> SolveStats:
        return SolveStats(self.steps + other.steps, self.slack_steps + other.slack_steps,
                          max(self.slack_max, other.slack_max), self.clamps + other.clamps,
                          max(self.clamp_max, other.clamp_max),
                          self.fallbacks + other.fallbacks)

    def to_metrics(self) -> dict[str, float]:
        return {"mpc_slack_steps": float(self.slack_steps), "mpc_slack_max": self.slack_max,
                "mpc_clamps": float(self.clamps), "mpc_clamp_max": self.clamp_max,
                "mpc_fallbacks": float(self.fallbacks)}
