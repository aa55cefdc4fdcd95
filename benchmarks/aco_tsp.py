"""Benchmark of the visiting-sequence stage (paper §3.5): ACO against the polished greedy route.

Run from the repository root::

    .venv/bin/python benchmarks/aco_tsp.py            # the table
    .venv/bin/python benchmarks/aco_tsp.py --compare  # also β and elitist variants
    .venv/bin/python benchmarks/aco_tsp.py --sizes 50 --large 1200  # long-route polish

Instances are seeded, so the lengths are reproducible; the times are wall-clock seconds of this
process. Columns:

* ``aco s`` / ``aco`` — :class:`AntColony` without polish, time and connection length;
* ``+pol s`` / ``aco+pol`` — polishing that route (2-opt + or-opt), time and length;
* ``2opt s`` / ``2opt(nn)`` — 2-opt + or-opt from the nearest-neighbour route, time and length;
* ``aco/2opt``, ``pol/2opt`` — the ACO and the polished ACO lengths over the 2-opt(NN) length;
* ``nn`` — the nearest-neighbour route length.

Lengths count connections only. "points" are cities in a 1 km square (sweeps of length 0, the
route from the first to the first: a closed tour); "random" sweeps are 20–100 m segments in
random directions in a 1 km square; "bands" are parallel sweeps 20 m apart, each band cut by
0–2 random gaps (obstacles), the home point at a corner.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from mavplan.planning.sequence import (
    AcoParams,
    AntColony,
    LocalSearchParams,
    NearestNeighbour,
    SequenceProblem,
    connection_length,
    polish,
)


def cities(n: int, seed: int) -> SequenceProblem:
    p = np.random.default_rng(seed).random((n, 2)) * 1000.0
    return SequenceProblem(np.stack([p, p], axis=1), p[0], p[0])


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


def problem_of(kind: str, n: int, seed: int) -> SequenceProblem:
    if kind == "points":
        return cities(n, seed)
    ends = random_sweeps(n, seed) if kind == "random" else band_sweeps(n, seed)
    home = np.array([500.0, -50.0]) if kind == "random" else np.array([-30.0, -30.0])
    return SequenceProblem(ends, home, home)


def sweep_row(kind: str, n: int, seed: int, params: AcoParams) -> str:
    problem = problem_of(kind, n, seed)

    def length(order):
        return connection_length(order, problem)

    order, t_aco = timed(AntColony(params).order, problem)
    polished, t_pol = timed(polish, order, problem)
    nn = NearestNeighbour(polish=None).order(problem)
    ref, t_ref = timed(polish, nn, problem)
    return row(
        kind, n, t_aco, length(order), t_pol, length(polished), t_ref, length(ref), length(nn)
    )


def large_rows(n: int, seed: int) -> None:
    """Polish of a long route: over the default neighbour lists (24 nearest) against lists of
    every node (every 2-opt move), from the same 5-iteration ACO route."""
    print(f"\n{'problem':<8}{'n':>6}{'aco':>10}{'nbr s':>8}{'nbr':>10}{'all s':>8}{'all':>10}")
    for kind in ("random", "bands"):
        problem = problem_of(kind, n, seed)
        order = AntColony(AcoParams(iterations=5)).order(problem)
        cells = []
        for params in (LocalSearchParams(), LocalSearchParams(neighbours=10**9)):
            polished, t = timed(polish, order, problem, params)
            cells.append(f"{t:>8.3f}{connection_length(polished, problem):>10.0f}")
        aco = connection_length(order, problem)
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
                problem = cities(n, 1000 + seed)
                ref = connection_length(NearestNeighbour().order(problem), problem)
                order = AntColony(params).order(problem)
                raw.append(connection_length(order, problem) / ref)
                pol.append(connection_length(polish(order, problem), problem) / ref)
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
    for kind in ("points", "random", "bands"):
        for n in args.sizes:
            print(sweep_row(kind, n, args.seed + n, params), flush=True)
    if args.large:
        large_rows(args.large, args.seed + args.large)
    if args.compare:
        compare([n for n in args.sizes if n <= 200], args.compare_seeds)


if __name__ == "__main__":
    main()
