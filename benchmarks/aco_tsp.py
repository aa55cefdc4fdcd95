"""Benchmark of the visiting-sequence stage (paper §3.5): ACO against 2-opt and nearest neighbour.

Run from the repository root::

    .venv/bin/python benchmarks/aco_tsp.py            # the table
    .venv/bin/python benchmarks/aco_tsp.py --compare  # also β and elitist variants
    .venv/bin/python benchmarks/aco_tsp.py --sizes 50 --large 1200  # long-route polish

Instances are seeded, so the lengths are reproducible; the times are wall-clock seconds of this
process. Columns:

* ``aco s`` / ``aco`` — :func:`aco_tour` (or :func:`order_sweeps` without polish), time and length;
* ``+pol s`` / ``aco+pol`` — polishing that tour (2-opt + or-opt), time and length;
* ``2opt s`` / ``2opt(nn)`` — 2-opt (TSP) or sweep 2-opt + or-opt (sweeps) from the
  nearest-neighbour tour, time and length;
* ``aco/2opt``, ``pol/2opt`` — the ACO and the polished ACO lengths over the 2-opt(NN) length;
* ``nn`` — the nearest-neighbour tour length.

Sweep instances count connection lengths only: "random" sweeps are 20–100 m segments in random
directions in a 1 km square, "bands" are parallel sweeps 20 m apart, each band cut by 0–2 random
gaps (obstacles), the home point at a corner.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from mavplan.planning.sequence import (
    AcoParams,
    aco_tour,
    greedy_sweeps,
    nearest_neighbour_tour,
    order_sweeps,
    polish_sweeps,
    polish_tour,
    sweep_connection_length,
    tour_length,
    two_opt,
)


def cities(n: int, seed: int) -> np.ndarray:
    p = np.random.default_rng(seed).random((n, 2)) * 1000.0
    return np.sqrt(((p[:, None, :] - p[None, :, :]) ** 2).sum(axis=-1))


def random_sweeps(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    a = rng.random((n, 2)) * 1000.0
    angle = rng.random(n) * np.pi
    b = a + np.column_stack([np.cos(angle), np.sin(angle)]) * (20 + 80 * rng.random(n))[:, None]
    return np.stack([a, b], axis=1)


def band_sweeps(n: int, seed: int) -> np.ndarray:
    """About n sweeps: parallel bands 20 m apart over 0–600 m, each cut by 0–2 gaps."""
    rng = np.random.default_rng(seed)
    out: list[tuple[tuple[float, float], tuple[float, float]]] = []
    band = 0
    while len(out) < n:
        x = 20.0 * band
        cuts = np.sort(rng.uniform(50, 550, size=rng.integers(0, 3)))
        edges = [0.0]
        for c in cuts:
            edges += [c - 15.0, c + 15.0]
        edges.append(600.0)
        for lo, hi in zip(edges[::2], edges[1::2]):
            if hi - lo > 10 and len(out) < n:
                out.append(((x, lo), (x, hi)))
        band += 1
    return np.array(out)


def row(label, n, t_aco, l_aco, t_pol, l_pol, t_2opt, l_2opt, l_nn) -> str:
    return (
        f"{label:<8}{n:>5}{t_aco:>8.3f}{l_aco:>10.0f}{t_pol:>8.3f}{l_pol:>10.0f}"
        f"{t_2opt:>8.3f}{l_2opt:>10.0f}{l_aco / l_2opt:>9.3f}{l_pol / l_2opt:>9.3f}{l_nn:>10.0f}"
    )


HEADER = (
    f"{'problem':<8}{'n':>5}{'aco s':>8}{'aco':>10}{'+pol s':>8}{'aco+pol':>10}"
    f"{'2opt s':>8}{'2opt(nn)':>10}{'aco/2opt':>9}{'pol/2opt':>9}{'nn':>10}"
)


def timed(fn, *args, **kwargs):
    t0 = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t0


def tsp_row(n: int, seed: int, params: AcoParams) -> str:
    d = cities(n, seed)
    tour, t_aco = timed(aco_tour, d, params)
    polished, t_pol = timed(polish_tour, tour, d)
    nn = nearest_neighbour_tour(d)
    ref, t_ref = timed(two_opt, nn, d)
    return row(
        "tsp",
        n,
        t_aco,
        tour_length(tour, d),
        t_pol,
        tour_length(polished, d),
        t_ref,
        tour_length(ref, d),
        tour_length(nn, d),
    )


def sweep_row(kind: str, n: int, seed: int, params: AcoParams) -> str:
    ends = random_sweeps(n, seed) if kind == "random" else band_sweeps(n, seed)
    home = np.array([500.0, -50.0]) if kind == "random" else np.array([-30.0, -30.0])

    def length(order):
        return sweep_connection_length(order, ends, home, home)

    order, t_aco = timed(order_sweeps, ends, home, home, params, polish=False)
    polished, t_pol = timed(polish_sweeps, order, ends, home, home)
    nn = greedy_sweeps(ends, home, home)
    ref, t_ref = timed(polish_sweeps, nn, ends, home, home)
    return row(
        kind, n, t_aco, length(order), t_pol, length(polished), t_ref, length(ref), length(nn)
    )


def large_rows(n: int, seed: int) -> None:
    """Polish of a long route (past ``_DENSE_TWO_OPT`` items): the neighbour-list 2-opt the
    planner uses (past ``_SPARSE_SWEEPS`` sweeps on costs computed on demand, no dense matrix)
    against the all-moves 2-opt over the dense matrix, from the same 5-iteration ACO route."""
    from mavplan.planning import sequence

    print(f"\n{'problem':<8}{'n':>6}{'aco':>10}{'nbr s':>8}{'nbr':>10}{'all s':>8}{'all':>10}")
    for kind in ("random", "bands"):
        ends = random_sweeps(n, seed) if kind == "random" else band_sweeps(n, seed)
        home = np.array([500.0, -50.0]) if kind == "random" else np.array([-30.0, -30.0])
        order = order_sweeps(ends, home, home, AcoParams(iterations=5), polish=False)
        cells = []
        dense, lazy = sequence._DENSE_TWO_OPT, sequence._SPARSE_SWEEPS
        for limit in (None, 10**9):
            if limit is not None:  # all moves need the rows of the dense matrix
                sequence._DENSE_TWO_OPT = sequence._SPARSE_SWEEPS = limit
            try:
                polished, t = timed(polish_sweeps, order, ends, home, home)
            finally:
                sequence._DENSE_TWO_OPT, sequence._SPARSE_SWEEPS = dense, lazy
            cells.append(f"{t:>8.3f}{sweep_connection_length(polished, ends, home, home):>10.0f}")
        aco = sweep_connection_length(order, ends, home, home)
        print(f"{kind:<8}{n:>6}{aco:>10.0f}" + "".join(cells), flush=True)


def compare(sizes: list[int], seeds: int) -> None:
    """Mean ACO length over 2-opt(NN), unpolished and polished, for parameter variants."""
    variants = {
        "default (β=5, e=l)": AcoParams(),
        "β=2": AcoParams(beta=2.0),
        "β=3": AcoParams(beta=3.0),
        "e=0 (paper's rule)": AcoParams(elitist=0.0),
        "ρ=0.3": AcoParams(rho=0.3),
        "all points (c=0)": AcoParams(candidates=0),
    }
    print(f"\n{'variant':<22}" + "".join(f"{'n=' + str(n):>16}" for n in sizes) + "   (aco, +pol)")
    for name, params in variants.items():
        cells = []
        for n in sizes:
            raw, pol = [], []
            for seed in range(seeds):
                d = cities(n, 1000 + seed)
                ref = tour_length(two_opt(nearest_neighbour_tour(d), d), d)
                tour = aco_tour(d, params)
                raw.append(tour_length(tour, d) / ref)
                pol.append(tour_length(polish_tour(tour, d), d) / ref)
            cells.append(f"{np.mean(raw):>8.3f}{np.mean(pol):>8.3f}")
        print(f"{name:<22}" + "".join(cells))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[50, 100, 200, 400])
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--compare", action="store_true", help="also compare parameter variants")
    parser.add_argument("--compare-seeds", type=int, default=4)
    parser.add_argument(
        "--large", type=int, default=0, help="also polish N sweeps: neighbour-list vs all-moves"
    )
    args = parser.parse_args()
    params = AcoParams()
    print(
        f"AcoParams: alpha={params.alpha} beta={params.beta} rho={params.rho} "
        f"K={params.deposit} ants=min(20, n) iterations={params.iterations} "
        f"elitist=l candidates={params.candidates} seed={params.seed}"
    )
    print(HEADER)
    for n in args.sizes:
        print(tsp_row(n, args.seed + n, params), flush=True)
    for kind in ("random", "bands"):
        for n in args.sizes:
            print(sweep_row(kind, n, args.seed + n, params), flush=True)
    if args.large:
        large_rows(args.large, args.seed + args.large)
    if args.compare:
        compare([n for n in args.sizes if n <= 200], args.compare_seeds)


if __name__ == "__main__":
    main()
