"""Published results to compare against (DESIGN.md's reading of the garbled tables)."""

# Jia, Ju & Wang, Table 2: peridynamics and, in the second column, Ji et al.'s DEM.
# Accelerations read 36.43 / 34.31 gal (the text's "50.45"/"54.51" contradict its 6.18% error).
JIA_JU_WANG_TABLE2 = {
    "F_max_N": (99.52e3, 100.08e3),
    "F_mean_N": (47.43e3, 44.42e3),
    "u_max_m": (0.26e-3, 0.22e-3),
    "u_mean_m": (0.062e-3, 0.09e-3),
    "a_max_m_s2": (0.3643, 0.3431),
}

REFERENCES = {"jia_ju_wang_table2": ("Jia, Ju & Wang, Table 2", ("paper PD", "DEM (Ji et al.)"),
                                     JIA_JU_WANG_TABLE2)}

# Tables 3-7 (sweeps around the base case: D = 2.0 m, T = 0.26 m (3 layers), v0 = 0.5 m/s).
# Table 5 is garbled in the text; DESIGN.md's reading. Keys: the swept value.
JIA_JU_WANG_SWEEPS = {
    "D_m": {  # Tables 3 and 4
        1.2: {"F_max_N": 91.04e3, "F_mean_N": 29.04e3, "u_max_m": 0.20e-3, "u_mean_m": 0.042e-3},
        1.6: {"F_max_N": 89.65e3, "F_mean_N": 38.11e3, "u_max_m": 0.21e-3, "u_mean_m": 0.055e-3},
        2.0: {"F_max_N": 99.52e3, "F_mean_N": 47.43e3, "u_max_m": 0.26e-3, "u_mean_m": 0.062e-3},
        2.4: {"F_max_N": 105.69e3, "F_mean_N": 51.31e3, "u_max_m": 0.29e-3, "u_mean_m": 0.065e-3},
    },
    "layers": {  # Table 5
        3: {"F_max_N": 99.52e3, "F_mean_N": 47.43e3, "u_max_m": 0.26e-3, "u_mean_m": 0.062e-3},
        4: {"F_max_N": 131.87e3, "F_mean_N": 56.84e3, "u_max_m": 0.27e-3, "u_mean_m": 0.064e-3},
        5: {"F_max_N": 163.46e3, "F_mean_N": 64.68e3, "u_max_m": 0.33e-3, "u_mean_m": 0.065e-3},
        6: {"F_max_N": 170.07e3, "F_mean_N": 69.06e3, "u_max_m": 0.45e-3, "u_mean_m": 0.072e-3},
    },
    "v0_m_s": {  # Tables 6 and 7 (velocity coefficient: mean vibration velocity / ice speed)
        0.3: {"F_max_N": 98.66e3, "F_mean_N": 45.21e3, "u_max_m": 0.29e-3, "u_mean_m": 0.059e-3,
              "v_mean_abs_m_s": 0.003982, "velocity_coefficient": 0.01327},
        0.5: {"F_max_N": 99.52e3, "F_mean_N": 47.43e3, "u_max_m": 0.26e-3, "u_mean_m": 0.062e-3,
              "v_mean_abs_m_s": 0.006992, "velocity_coefficient": 0.01398},
        0.7: {"F_max_N": 102.62e3, "F_mean_N": 50.06e3, "u_max_m": 0.21e-3, "u_mean_m": 0.068e-3,
              "v_mean_abs_m_s": 0.007739, "velocity_coefficient": 0.01106},
        0.9: {"F_max_N": 110.27e3, "F_mean_N": 54.32e3, "u_max_m": 0.17e-3, "u_mean_m": 0.070e-3,
              "v_mean_abs_m_s": 0.009595, "velocity_coefficient": 0.01066},
    },
}
