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
