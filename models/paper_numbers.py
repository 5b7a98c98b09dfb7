"""The paper's own numbers (docs/method.md, "What the paper reports") and its car (the inferred
vehicle table, docs/method.md "Vehicle"), in one place: the defaults of the vehicle, the MPC and
pure pursuit read them, the validation stages compare against them and the report prints them
beside ours. Units in the key names or comments; nothing here is fitted."""

from __future__ import annotations

PAPER = {
    "quintic": [1.3407, 0.3752, -0.3587, 0.1399, -0.0183, 0.00078445],  # Eq. 11, a0..a5
    "sigmoid": [12.7444, -0.4156, 1.9219, -0.8286],  # Eq. 14, b0..b3
    "w1": 0.887, "J1": 3.105708, "sa_iteration": 30,
    "start_range": (8.01, 8.41),  # feasible start x, m (Figs. 10-11)
    "np": 46, "nc": 9, "J2": 4.021, "np_iteration": 24,
    "table2": {46: (0.0072, 0.6119), 25: (0.0075, 0.6591), 35: (0.0074, 0.6344),
               45: (0.0072, 0.6192), 55: (0.0073, 0.6336)},  # Np: (max, total lateral error, m)
    "ld": -0.5,  # preview distance, m
    "mpc": {"max_lateral_error_m": 0.0072, "mean_lateral_error_m": 0.0043,
            "final_lateral_error_m": 0.0036, "max_steer_rad": 0.5173,
            "max_steer_error_rad": 0.0685, "mean_steer_error_rad": 0.0361,
            "final_steer_error_rad": -0.0035, "max_yaw_error_rad": 0.0339,
            "mean_yaw_error_rad": 0.0111, "final_yaw_rad": -0.0054},
    "pp": {"max_lateral_error_m": 0.0087, "mean_lateral_error_m": 0.0056,
           "final_lateral_error_m": 0.0045, "max_steer_rad": 0.5262,
           "max_steer_error_rad": 0.2002, "mean_steer_error_rad": 0.0596,
           "final_steer_error_rad": 0.0745, "max_yaw_error_rad": 0.0367,
           "mean_yaw_error_rad": 0.0291, "final_yaw_rad": -0.0059},
    "apollo_max_error_m": 0.057,  # the real kit's max tracking error (sec. 5.2)
}
PAPER_GOAL = (1.20, 1.48)  # m, the paper car's goal P2
FIG5_STARTS = [(8.05, 3.60), (8.15, 3.60), (8.15, 3.70), (8.25, 3.60), (8.15, 3.50)]  # m
PAPER_W1 = PAPER["w1"]
PAPER_NP = PAPER["np"]  # the tuned MPC prediction horizon Np, steps
PAPER_NC = PAPER["nc"]  # its control horizon Nc = round(0.2 Np), steps
PAPER_LD_M = PAPER["ld"]  # pure pursuit's preview distance, m (negative: reversing)

# The paper car (its Table 3 is missing from the text; docs/method.md infers it): the paper
# states the steering limit; the wheelbase, overhangs and width follow from its own thresholds.
PAPER_CAR = {
    "wheelbase_m": 2.6,  # l: the quintic's curvature checks bound it to (2.566, 2.636] m
    "front_overhang_m": 0.75,  # l_f: clears the slot's front corner from x = 8.41 m
    "rear_overhang_m": 0.95,  # l_r: the goal's x 1.20 m less e1 = 0.25 m
    "width_m": 1.64,  # W: the goal's y 1.48 m plus W / 2 is Lp - e2
    "max_steer_rad": 0.5546,  # delta_max, stated by the paper
}
PAPER_CAR_LENGTH_M = (PAPER_CAR["front_overhang_m"] + PAPER_CAR["wheelbase_m"]
                      + PAPER_CAR["rear_overhang_m"])  # 4.30 m: the scale of length rules


def length_scale(car_length_m: float) -> float:
    """The car's length over the paper car's (dimensionless): the factor by which lengths and
    thresholds given for the paper car scale to another car."""
    return car_length_m / PAPER_CAR_LENGTH_M

