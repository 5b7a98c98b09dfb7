"""The paper's method (paper section 3): the quintic polynomial and the improved sigmoid
(Eqs. 4-15), their blend ``h = w1 f + (1 - w1) g`` scored by the objective J1 (Eq. 16) and
tuned by simulated annealing (Table 1, Eq. 17), the plan with its approach from any stop, and
the feasible range of start positions (Figs. 10-11)."""
