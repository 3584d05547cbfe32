"""The paper's Tables 2–5, reproduced from computation.

Expected numbers below are the paper's printed values; every computed number comes from fourtle.

Why tolerances: the paper prints its inputs rounded to 3 decimals, and the sequences of Table 2
are ill-conditioned (late rows amplify an input change by up to ~1000x).  So each table is
checked twice:
* from the printed inputs (what a user types), rows agree to the drift that rounding explains;
* from an input inside the printed rounding box (each angle within ±0.0005° of the printed one),
  every row of Table 2 agrees to the printed precision (≤ 0.0006°: 0.0005 of rounding in the
  table plus the step of the search that found the input).
The bounds of Tables 3–5 are formulas of the initial angles and are checked from the printed inputs.
"""


import pytest

from fourtle import Triangle, analyze, preset

TABLE2 = {
    "T1": [(145.455, 32.595, 1.950), (143.292, 34.545, 2.164), (140.885, 36.708, 2.407),
           (138.200, 39.115, 2.684), (135.202, 41.800, 2.998), (131.850, 44.798, 3.351),
           (128.107, 48.150, 3.743), (123.937, 51.893, 4.170), (119.316, 56.063, 4.621),
           (114.235, 60.684, 5.081), (108.715, 65.765, 5.520), (102.811, 71.285, 5.904),
           (96.618, 77.189, 6.193), (90.266, 83.382, 6.352), (89.734, 83.907, 6.359),
           (90.266, 83.382, 6.352)],
    "T2": [(173.972, 5.423, 0.605), (173.216, 6.028, 0.756), (172.245, 6.784, 0.971),
           (170.952, 7.755, 1.293), (169.148, 9.048, 1.804), (166.462, 10.852, 2.686),
           (162.066, 13.538, 4.396), (153.735, 17.934, 8.331), (133.923, 26.265, 19.812),
           (84.274, 49.648, 46.077), (95.726, 43.599, 40.676), (84.274, 49.648, 46.077)],
    "T3": [(169.900, 8.572, 1.527), (167.721, 10.100, 2.180), (164.371, 12.279, 3.349),
           (158.625, 15.629, 5.747), (146.921, 21.375, 11.704), (117.268, 33.079, 29.652),
           (63.237, 62.732, 54.031), (116.763, 33.270, 29.967), (63.237, 62.732, 54.031)],
    "T4": [(114.624, 54.900, 10.475), (102.073, 65.376, 12.551), (88.250, 77.927, 13.824),
           (91.750, 74.623, 13.627), (88.250, 77.927, 13.824)],
}
K_PRINTED = {"T1": 15, "T2": 11, "T3": 8, "T4": 4}
TABLE3 = {  # RI bound, improved bound, quasi-exact bound
    "T1": (45, 30, 16), "T2": (190, 140, 11), "T3": (73, 54, 8), "T4": (7, 4, 4),
}
# (gamma0, alpha0) inside the printed rounding box that reproduce Table 2 to printed precision,
# found by a grid search over the box (beta0 = 180 - gamma0 - alpha0)
FITTED = {"T1": (145.455325, 1.94975), "T2": (173.97198, 0.60471),
          "T3": (169.90045, 1.527375), "T4": (114.62435, 10.475375)}


def rows_of(t, n):
    a = analyze(t, 0)
    return [a.classes[i if i < a.K else a.cycle_start].angles_deg for i in range(n)], a


def max_dev(rows, printed):
    return max(abs(x - y) for r, p in zip(rows, printed) for x, y in zip(r, p))


@pytest.mark.parametrize("name", ["T1", "T2", "T3", "T4"])
def test_table2_number_of_dissimilar_triangles(name):
    assert analyze(preset(name), 0).K == K_PRINTED[name]
    g, a = FITTED[name]
    assert analyze(Triangle.from_angles(g, 180 - g - a, a), 0).K == K_PRINTED[name]


@pytest.mark.parametrize("name,drift", [("T1", 0.012), ("T4", 0.0015)])
def test_table2_rows_from_printed_inputs(name, drift):
    printed = TABLE2[name]
    rows, a = rows_of(preset(name), len(printed))
    # the first rows agree to the printed precision; later ones drift as rounding explains
    assert max_dev(rows[:3], printed[:3]) <= 0.0015
    assert max_dev(rows, printed) <= drift
    # the repeated last row is the start of the final cycle
    assert rows[-1] == rows[a.cycle_start]


@pytest.mark.parametrize("name", ["T1", "T2", "T3", "T4"])
def test_table2_all_rows_from_an_input_within_the_printed_rounding(name):
    g, a = FITTED[name]
    pg, pb, pa = TABLE2[name][0]
    assert abs(g - pg) <= 0.0005 and abs(a - pa) <= 0.0005 and abs((180 - g - a) - pb) <= 0.0005
    rows, _ = rows_of(Triangle.from_angles(g, 180 - g - a, a), len(TABLE2[name]))
    assert max_dev(rows, TABLE2[name]) <= 0.0006


@pytest.mark.parametrize("name", ["T1", "T2", "T3", "T4"])
def test_table3_exactly(name):
    b = analyze(preset(name), 0).bounds
    assert (b["ri_bound"].value, b["improved_bound"].value, b["quasi_exact_bound"].value) == TABLE3[name]
    assert b["exact_procedure"].value == K_PRINTED[name]
    assert all(b[k].holds for k in ("ri_bound", "improved_bound", "quasi_exact_bound", "exact_procedure"))


# Table 4: (alpha0, L_Bound, alpha_MAX, U_Bound)
TABLE4 = {"T1": (1.950, 6.356, 6.359, 6.376), "T2": (0.605, 46.774, 46.077, 56.022),
          "T3": (1.527, 45.553, 54.031, 54.032), "T4": (10.475, 13.736, 13.824, 13.937)}


@pytest.mark.parametrize("name", ["T1", "T2", "T4"])
def test_table4_bounds_from_printed_inputs(name):
    _, low, _, up = TABLE4[name]
    b = analyze(preset(name), 0).bounds
    assert b["alpha_max_lower"].value == pytest.approx(low, abs=0.0005)
    assert b["alpha_max_upper"].value == pytest.approx(up, abs=0.0005)


def test_table4_triangle3_bounds():
    # T3's printed angles sum to 179.999; fourtle rescales them to 180 (SPEC), which moves
    # L_Bound by 0.002.  The printed U_Bound 54.032 is not what the printed angles give
    # (54.020 unrescaled, 54.024 rescaled): a discrepancy in the paper, kept visible here.
    b = analyze(preset("T3"), 0).bounds
    assert b["alpha_max_lower"].value == pytest.approx(45.553, abs=0.003)
    assert b["alpha_max_upper"].value == pytest.approx(54.024, abs=0.0005)
    assert abs(b["alpha_max_upper"].value - 54.032) > 0.005


@pytest.mark.parametrize("name", ["T1", "T2", "T3", "T4"])
def test_table4_alpha_max(name):
    g, a = FITTED[name]
    b = analyze(Triangle.from_angles(g, 180 - g - a, a), 0).bounds
    assert b["alpha_max_lower"].observed == pytest.approx(TABLE4[name][2], abs=0.0006)


def test_table4_triangle2_violates_the_lower_bound_as_the_paper_notes():
    b = analyze(preset("T2"), 0).bounds["alpha_max_lower"]
    assert b.value > b.observed and not b.holds
    # the paper excuses it with the hypothesis of the *upper* line of eq. (9), which T2 fails
    assert not analyze(preset("T2"), 0).bounds["alpha_max_upper"].hypothesis_met


# Table 5: (beta0, beta_MAX, U_Bound) for T1 and T2 (the rows for T3, T4 are cut off in our copy)
TABLE5 = {"T1": (32.595, 77.189, 83.644), "T2": (5.423, 26.265, 43.226)}


@pytest.mark.parametrize("name", ["T1", "T2"])
def test_table5_upper_bound(name):
    b = analyze(preset(name), 0).bounds["beta_upper"]
    assert b.value == pytest.approx(TABLE5[name][2], abs=0.0005)
    assert b.holds


def test_table5_beta_max_triangle2():
    g, a = FITTED["T2"]
    b = analyze(Triangle.from_angles(g, 180 - g - a, a), 0).bounds["beta_upper"]
    assert b.observed == pytest.approx(26.265, abs=0.0006)


def test_table5_beta_max_triangle1_skips_the_obtuse_t13():
    # The paper's beta_MAX for T1 is beta_12 = 77.189, but t_13 (gamma = 90.266 > 90) is obtuse
    # too and its beta is 83.382.  fourtle takes the maximum over all obtuse t_i, as printed.
    g, a = FITTED["T1"]
    an = analyze(Triangle.from_angles(g, 180 - g - a, a), 0)
    assert an.classes[13].obtuse
    assert an.classes[12].angles_deg[1] == pytest.approx(77.189, abs=0.0006)
    assert an.bounds["beta_upper"].observed == pytest.approx(an.classes[13].angles_deg[1])
    assert an.bounds["beta_upper"].observed == pytest.approx(83.382, abs=0.0006)
    assert an.bounds["beta_upper"].holds  # 83.382 <= 83.644 still


def test_corollary13_fails_for_triangle4():
    b = analyze(preset("T4"), 0).bounds["alpha_min_cor13"]
    # alpha_N / 2 = 6.912 < alpha_0, so the claim reads alpha_min = 6.912, but the smallest
    # angle of the whole orbit is alpha_0 = 10.475
    assert b.value == pytest.approx(13.824 / 2, abs=0.001)
    assert b.observed == pytest.approx(10.475, abs=0.001)
    assert b.hypothesis_met and not b.holds
