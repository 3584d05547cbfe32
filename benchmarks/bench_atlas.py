"""Speed of the shape-space atlas against the scalar exact core, in one run.

A ``1024 × 1024`` grid over the normalized region (734 580 shapes inside it) is computed by the
vectorized atlas (orbit and every claim of SPEC §4), and a random sample of the same grid's shapes
by the scalar exact core: ``compute_orbit`` alone, and ``compute_orbit`` + ``bounds.evaluate``
(what the atlas holds per shape).  The vectorized orbit alone (``claims=False``) is timed too, so
both like-for-like ratios are shown.  The sample also spot-checks that both give the same answers.

    python benchmarks/bench_atlas.py [--resolution 1024] [--sample 3000] [--repeat 5]

Prints a table and writes benchmarks/results/bench_atlas.json.  Targets: the grid in < 2 s and at
least 100× the scalar throughput.  The machines are shared and noisy: medians of repeats.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

from _timing import timed  # benchmarks/ is on sys.path when a script runs
from fourtle.core.atlas import CLAIM_KEYS, compute_atlas, evaluate_triples, grid_axes
from fourtle.core.bounds import evaluate
from fourtle.core.orbit import compute_orbit


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--resolution", type=int, default=1024)
    ap.add_argument("--sample", type=int, default=3000, help="shapes computed by the scalar core")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "bench_atlas.json"))
    args = ap.parse_args()

    compute_atlas(64)  # warm up numpy
    t_grid, t_grid_min, atlas = timed(lambda: compute_atlas(args.resolution), args.repeat)
    n_shapes = int(atlas.mask.sum())

    X, Y, L = grid_axes(args.resolution)
    jj, ii = np.nonzero(atlas.mask)
    a = np.full(ii.size, L * L, np.int64)
    b = (L - X[ii]) ** 2 + Y[jj] ** 2
    c = X[ii] ** 2 + Y[jj] ** 2
    t_orb, t_orb_min, _ = timed(lambda: evaluate_triples(a, b, c, claims=False), args.repeat)

    rng = np.random.default_rng(args.seed)
    pick = rng.choice(ii.size, min(args.sample, ii.size), replace=False)
    triples = [atlas.squared_edges(int(ii[p]), int(jj[p])) for p in pick]
    t0 = time.perf_counter()
    orbits = [compute_orbit(t) for t in triples]
    t_sc_orbit = time.perf_counter() - t0
    t0 = time.perf_counter()
    evals = [evaluate(compute_orbit(t)) for t in triples]
    t_sc_full = time.perf_counter() - t0

    mismatches = 0
    for p, o, bd in zip(pick, orbits, evals):
        i, j = int(ii[p]), int(jj[p])
        ok = atlas.fields["K"][j, i] == o.K and atlas.fields["ending_case"][j, i] == o.ending_case
        ok = ok and all(atlas.holds[k][j, i] == bd[k].holds and atlas.hypothesis_met[k][j, i] == bd[k].hypothesis_met
                        for k in CLAIM_KEYS)
        mismatches += not ok

    us = lambda t, n: 1e6 * t / n  # noqa: E731
    rows = [
        ("atlas: orbit + every claim (vectorized)", n_shapes, t_grid, us(t_grid, n_shapes)),
        ("atlas: orbit only (vectorized, claims=False)", n_shapes, t_orb, us(t_orb, n_shapes)),
        ("scalar exact: compute_orbit + bounds.evaluate", len(triples), t_sc_full, us(t_sc_full, len(triples))),
        ("scalar exact: compute_orbit only", len(triples), t_sc_orbit, us(t_sc_orbit, len(triples))),
    ]
    speed_full = us(t_sc_full, len(triples)) / us(t_grid, n_shapes)
    speed_orbit = us(t_sc_orbit, len(triples)) / us(t_orb, n_shapes)
    speed_vs_orbit = us(t_sc_orbit, len(triples)) / us(t_grid, n_shapes)
    scalar_grid_estimate = us(t_sc_full, len(triples)) * n_shapes / 1e6

    print(f"Atlas benchmark: {args.resolution}×{args.resolution} grid, {n_shapes:,} shapes in the region, "
          f"K up to {int(atlas.fields['K'].max())}, mean K {atlas.fields['K'][atlas.mask].mean():.2f}; "
          f"median of {args.repeat}")
    w = max(len(r[0]) for r in rows)
    print(f"  {'':<{w}}  {'shapes':>9}  {'seconds':>8}  {'µs/shape':>9}")
    for name, n, t, u in rows:
        print(f"  {name:<{w}}  {n:>9,}  {t:>8.3f}  {u:>9.3f}")
    print(f"  grid time {t_grid:.3f} s (best {t_grid_min:.3f} s; target < 2 s): "
          f"{'met' if t_grid < 2 else 'NOT met'}")
    print(f"  throughput, atlas vs scalar orbit + claims (same quantities): {speed_full:.0f}× "
          f"(target ≥ 100×: {'met' if speed_full >= 100 else 'NOT met'}); the scalar core would need "
          f"~{scalar_grid_estimate:.0f} s for the grid")
    print(f"  throughput, vectorized orbit only vs scalar compute_orbit only: {speed_orbit:.0f}×")
    print(f"  throughput, full atlas vs scalar compute_orbit only: {speed_vs_orbit:.0f}×")
    print(f"  spot check on the {len(triples):,} sampled shapes: {mismatches} disagreements with the exact core")

    result = {
        "resolution": args.resolution, "shapes": n_shapes, "repeat": args.repeat,
        "grid_seconds_median": t_grid, "grid_seconds_min": t_grid_min, "orbit_only_seconds_median": t_orb,
        "scalar_sample": len(triples), "scalar_orbit_seconds": t_sc_orbit, "scalar_full_seconds": t_sc_full,
        "us_per_shape": {r[0]: r[3] for r in rows},
        "speedup_full_vs_scalar_full": speed_full, "speedup_orbit_vs_scalar_orbit": speed_orbit,
        "speedup_full_vs_scalar_orbit": speed_vs_orbit, "spot_check_disagreements": mismatches,
        "K_max": int(atlas.fields["K"].max()), "capped": int(atlas.capped.sum()),
        "targets": {"grid_under_2s": t_grid < 2, "speedup_at_least_100x": speed_full >= 100},
        "machine": {"python": platform.python_version(), "numpy": np.__version__, "platform": platform.platform()},
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    print(f"  wrote {args.out}")


if __name__ == "__main__":
    main()
