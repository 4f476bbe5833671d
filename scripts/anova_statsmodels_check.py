#!/usr/bin/env python3
"""Reference values for `stats/anova.rs` (test `three_way_against_statsmodels`).

A balanced 3 x 4 x 2 full factorial with R = 3 replicates per cell. Runs are
numbered i = ((a * 4 + b) * 2 + c) * 3 + r (r fastest) and their value is

    y = 1 + 0.5 a + 0.2 b^2 + 0.1 a b + 0.3 a c - 0.15 b c + 0.08 a b c
        + 0.4 sin(7 i)

(the same formula is written in the Rust test). The full three-way model
y ~ C(a)*C(b)*C(c) is fitted by ordinary least squares and its ANOVA table
printed (type II; balanced, so types I, II and III coincide -- checked below).
The test also checks the one-way p-value of the fallback identity by SciPy.

Usage: python3 statsmodels_check.py   (pip install statsmodels pandas scipy)
Versions used for the quoted values: statsmodels 0.15.0, pandas 3.1.2,
numpy and scipy as printed.
"""
import math

import numpy as np
import pandas as pd
import scipy
import statsmodels
import statsmodels.api as sm
import statsmodels.formula.api as smf
from scipy import stats

LEVELS = (3, 4, 2)
R = 3


def design():
    rows = []
    i = 0
    for a in range(LEVELS[0]):
        for b in range(LEVELS[1]):
            for c in range(LEVELS[2]):
                for _ in range(R):
                    y = (1 + 0.5 * a + 0.2 * b**2 + 0.1 * a * b + 0.3 * a * c
                         - 0.15 * b * c + 0.08 * a * b * c + 0.4 * math.sin(7 * i))
                    rows.append((a, b, c, y))
                    i += 1
    return pd.DataFrame(rows, columns=["a", "b", "c", "y"])


def main():
    print("statsmodels", statsmodels.__version__, "pandas", pd.__version__,
          "numpy", np.__version__, "scipy", scipy.__version__)
    df = design()
    model = smf.ols("y ~ C(a)*C(b)*C(c)", data=df).fit()
    table2 = sm.stats.anova_lm(model, typ=2)
    table1 = sm.stats.anova_lm(model, typ=1)
    # Balanced: the sequential (type I) SS equal the type II SS.
    assert np.allclose(table1["sum_sq"].values, table2["sum_sq"].values, rtol=1e-12)
    total = float(((df.y - df.y.mean()) ** 2).sum())
    print("SS_total", repr(total))
    for name, row in table2.iterrows():
        print(f"{name:16s} sum_sq={float(row['sum_sq'])!r} df={float(row['df'])!r} "
              f"F={float(row['F'])!r} PR(>F)={float(row['PR(>F)'])!r}")
    # Hand-computed 2 x 3 example (test `two_by_three_by_hand`): p of F(1, 6) = 6.75.
    print("F(1,6) sf at 6.75:", repr(float(stats.f.sf(6.75, 1, 6))))
    print("F(2,6) sf at 6.25:", repr(float(stats.f.sf(6.25, 2, 6))), "exact (12/37)^3 =", repr((12 / 37) ** 3))
    print("F(2,6) sf at 0.25:", repr(float(stats.f.sf(0.25, 2, 6))), "exact 1728/2197 =", repr(1728 / 2197))


if __name__ == "__main__":
    main()
