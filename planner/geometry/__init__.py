"""Clearance geometry shared by every planner: the car's footprint against the obstacles
(Eq. 2; one pose at a time or a whole path), the overlap test with its distance field and
disc cover, convex pieces, the car's parts under the 2.5-D height rule, and the front tyres'
sweep when the car steers at standstill."""
