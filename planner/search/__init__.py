"""The search planner, for slots the paper's single curve cannot park in: exit-first (the car
driven out of the goal backwards, then joined to the start), Hybrid A* with its grid
heuristic, Reeds-Shepp shots (from ``rsplan``), the reversed-trials construction for tight
parallel slots, curvature ramps and the smoother that turns arcs into trackable segments."""
