"""A minimal controller plugin (docs/plugins.md): pure pursuit with a preview of a fifth of the
wheelbase along the path.

    parksuite track --controller examples/short_preview.py:ShortPreview --sim mujoco
"""

import math

from parksuite.control import Command


class ShortPreview:
    def __init__(self, reference, vehicle, *, dt):
        self.ref, self.l, self.dt, self.lim = reference, vehicle.wheelbase, dt, vehicle.max_steer

    def reset(self):
        self.ref.reset()

    def step(self, obs):
        _, s, _ = self.ref.nearest(obs.x, obs.y)
        px, py, _, _ = self.ref.point_at(min(s + 0.2 * self.l, self.ref.path.length))
        dx, dy = px - obs.x, py - obs.y
        e = -math.sin(obs.yaw) * dx + math.cos(obs.yaw) * dy  # preview point, left of heading
        d2 = max(dx * dx + dy * dy, 1e-6)
        delta = max(-self.lim, min(self.lim, math.atan(2 * self.l * e / d2)))
        return Command(steer=delta, speed=self.ref.speed_command(s, self.dt))
