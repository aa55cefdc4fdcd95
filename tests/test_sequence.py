"""Visiting sequence (paper §3.5): the ant colony TSP, its polishing, the sweep order, Zamboni."""

import math

import numpy as np
import pytest

from mavplan.planning import sequence
from mavplan.planning.sequence import (
    AcoParams,
    aco_tour,
    greedy_polished_sweeps,
    greedy_sweeps,
    nearest_neighbour_tour,
    or_opt,
    order_sweeps,
    polish_sweeps,
    polish_tour,
    sweep_connection_length,
    tour_length,
    two_opt,
    zamboni_gap,
    zamboni_order,
)


def distances(points: np.ndarray) -> np.ndarray:
    return np.sqrt(((points[:, None, :] - points[None, :, :]) ** 2).sum(axis=-1))


def random_cities(n: int, seed: int) -> np.ndarray:
    return distances(np.random.default_rng(seed).random((n, 2)) * 1000.0)


def is_permutation(tour, n: int) -> bool:
    return sorted(np.asarray(tour).tolist()) == list(range(n))


def best_two_opt_gain(tour: np.ndarray, d: np.ndarray) -> float:
    """Brute force: the largest length decrease of any single segment reversal."""
    n = len(tour)
    best = 0.0
    for i in range(n - 1):
        for j in range(i + 2, n):
            a, b, c, e = tour[i], tour[i + 1], tour[j], tour[(j + 1) % n]
            if a == e:
                continue
            best = max(best, d[a, b] + d[c, e] - d[a, c] - d[b, e])
    return best


def lawnmower(n: int = 20, spacing: float = 10.0, length: float = 100.0) -> np.ndarray:
    """n parallel north-south sweeps, ``spacing`` apart; end 0 is the south end."""
    x = spacing * np.arange(n)
    return np.stack(
        [np.column_stack([x, np.zeros(n)]), np.column_stack([x, np.full(n, length)])], axis=1
    )


def check_order(order, n: int) -> None:
    assert sorted(i for i, _ in order) == list(range(n))
    assert all(isinstance(flip, bool) for _, flip in order)


# ---- aco_tour -------------------------------------------------------------------------------


def test_points_on_a_circle_give_the_regular_polygon():
    n = 30
    theta = 2 * np.pi * np.arange(n) / n
    points = np.column_stack([np.cos(theta), np.sin(theta)])[
        np.random.default_rng(3).permutation(n)
    ]
    d = distances(points)
    tour = aco_tour(d, AcoParams())
    assert is_permutation(tour, n) and tour[0] == 0
    perimeter = n * 2 * math.sin(math.pi / n)
    assert tour_length(tour, d) == pytest.approx(perimeter, rel=1e-9)


def test_random_50_cities_within_5_percent_of_converged_two_opt():
    d = random_cities(50, seed=11)
    reference = two_opt(nearest_neighbour_tour(d), d)
    assert best_two_opt_gain(reference, d) < 1e-9  # the reference really is 2-opt converged
    tour = aco_tour(d, AcoParams(seed=0))
    assert is_permutation(tour, 50)
    assert tour_length(tour, d) <= 1.05 * tour_length(reference, d)


def test_same_seed_same_tour_and_seeds_matter():
    d = random_cities(50, seed=5)
    params = AcoParams(seed=7, iterations=10)
    first = aco_tour(d, params)
    assert np.array_equal(first, aco_tour(d, params))
    others = [aco_tour(d, AcoParams(seed=s, iterations=10)) for s in range(1, 6)]
    assert any(not np.array_equal(first, t) for t in others)


def test_exact_eq3_without_candidate_lists_also_works():
    d = random_cities(40, seed=2)
    reference = two_opt(nearest_neighbour_tour(d), d)
    tour = aco_tour(d, AcoParams(candidates=0))
    assert is_permutation(tour, 40)
    assert tour_length(tour, d) <= 1.05 * tour_length(reference, d)


def test_asymmetric_costs_follow_the_cheap_direction():
    n = 25
    d = np.full((n, n), 10.0)
    perm = np.random.default_rng(4).permutation(n)
    d[perm, np.roll(perm, -1)] = 1.0  # one directed cycle is cheap, its reverse is not
    tour = aco_tour(d, AcoParams())
    assert tour_length(tour, d) == pytest.approx(n)


def test_forbidden_edges_are_avoided():
    d = random_cities(30, seed=8)
    nn = nearest_neighbour_tour(d)
    a, b = nn[3], nn[4]  # forbid an edge the greedy tour uses
    d[a, b] = d[b, a] = np.inf
    tour = aco_tour(d, AcoParams())
    edges = set(zip(tour, np.roll(tour, -1)))
    assert (a, b) not in edges and (b, a) not in edges


@pytest.mark.parametrize("n", [0, 1, 2, 3, 4])
def test_tiny_instances(n):
    d = random_cities(n, seed=1) if n else np.zeros((0, 0))
    tour = aco_tour(d)
    assert is_permutation(tour, n)
    assert is_permutation(polish_tour(tour, d), n)


def test_bad_inputs():
    with pytest.raises(ValueError):
        aco_tour(np.zeros((3, 4)))
    with pytest.raises(ValueError):
        aco_tour(np.full((4, 4), np.nan))
    with pytest.raises(ValueError):
        aco_tour(-np.ones((4, 4)))
    for bad in ({"rho": 0.0}, {"rho": 1.5}, {"ants": 0}, {"iterations": 0}, {"deposit": 0.0}):
        with pytest.raises(ValueError):
            AcoParams(**bad)


# ---- 2-opt / or-opt -------------------------------------------------------------------------


def test_two_opt_converges_and_keeps_the_start():
    d = random_cities(60, seed=21)
    start = np.random.default_rng(0).permutation(60)
    tour = two_opt(start, d)
    assert is_permutation(tour, 60) and tour[0] == start[0]
    assert tour_length(tour, d) < tour_length(start, d)
    assert best_two_opt_gain(tour, d) < 1e-9
    assert np.array_equal(two_opt(tour, d), tour)  # deterministic, idempotent


def test_or_opt_moves_a_misplaced_point():
    # Points along a line visited out of order: moving point 2 back into place is one or-opt move.
    x = np.array([0.0, 1.0, 3.0, 4.0, 2.0, 5.0, 6.0, 7.0])
    d = distances(np.column_stack([x, np.zeros_like(x)]))
    tour = np.arange(8)
    better = or_opt(tour, d)
    assert is_permutation(better, 8)
    assert tour_length(better, d) == pytest.approx(14.0)  # there and back along the line


def test_polishing_never_lengthens_even_with_asymmetric_costs():
    rng = np.random.default_rng(9)
    d = rng.random((40, 40)) * 100
    tour = rng.permutation(40)
    for fn in (two_opt, or_opt, polish_tour):
        polished = fn(tour, d)
        assert is_permutation(polished, 40)
        assert tour_length(polished, d) <= tour_length(tour, d) + 1e-9


def test_polish_improves_the_colony_tour():
    d = random_cities(120, seed=33)
    tour = aco_tour(d, AcoParams(iterations=10))
    polished = polish_tour(tour, d)
    assert tour_length(polished, d) <= tour_length(tour, d)
    assert best_two_opt_gain(polished, d) < 1e-9


# ---- sweeps ---------------------------------------------------------------------------------


def test_lawnmower_field_is_flown_as_a_serpentine():
    ends = lawnmower(20)
    start, end = np.array([0.0, -10.0]), np.array([190.0, -10.0])
    for polish in (False, True):
        order = order_sweeps(ends, start, end, AcoParams(), polish=polish)
        check_order(order, 20)
        # 10 m from p to sweep 0, 19 turns of 10 m, 10 m from sweep 19 to q: the lower bound.
        assert sweep_connection_length(order, ends, start, end) == pytest.approx(210.0, rel=1e-9)
        assert order == [(i, i % 2 == 1) for i in range(20)]
    exact = order_sweeps(ends, start, end, AcoParams(candidates=0, ants=1, iterations=3))
    assert sweep_connection_length(exact, ends, start, end) == pytest.approx(210.0, rel=1e-9)


def test_start_and_end_are_honoured():
    ends = lawnmower(21)
    start, end = np.array([200.0, -10.0]), np.array([0.0, 110.0])  # p south-east, q north-west
    order = order_sweeps(ends, start, end)
    check_order(order, 21)
    assert order[0] == (20, False)  # entered at its south end, next to p
    assert order[-1] == (0, False)  # left at its north end, next to q
    assert sweep_connection_length(order, ends, start, end) == pytest.approx(220.0)


@pytest.mark.parametrize("sparse_from", [sequence._SPARSE_SWEEPS, 0])  # dense, forced sparse
def test_three_dimensional_sweep_ends(monkeypatch, sparse_from):
    monkeypatch.setattr(sequence, "_SPARSE_SWEEPS", sparse_from)
    ends2 = lawnmower(12)
    ends = np.concatenate([ends2, np.full((12, 2, 1), 60.0)], axis=2)
    start, end = np.array([0.0, 0.0, 0.0]), np.array([110.0, 0.0, 0.0])
    order = order_sweeps(ends, start, end)
    check_order(order, 12)
    assert sweep_connection_length(order, ends, start, end) == pytest.approx(60 + 11 * 10 + 60)


def forbid_between(sweep_a: int, sweep_b: int, spacing: float = 10.0, penalty: float = 1e9):
    """Euclidean connections, except any between sweeps a and b costs ``penalty``."""

    def cost(exits: np.ndarray, entries: np.ndarray) -> np.ndarray:
        length = np.sqrt(((exits - entries) ** 2).sum(axis=-1))
        on_field = (exits[:, 1] >= 0) & (entries[:, 1] >= 0)  # not p or q
        sa, sb = np.round(exits[:, 0] / spacing), np.round(entries[:, 0] / spacing)
        bad = on_field & (((sa == sweep_a) & (sb == sweep_b)) | ((sa == sweep_b) & (sb == sweep_a)))
        return np.where(bad, penalty, length)

    return cost


@pytest.mark.parametrize("penalty", [1e9, np.inf])
def test_a_forbidden_connection_is_avoided(penalty):
    ends = lawnmower(20)
    start, end = np.array([0.0, -10.0]), np.array([190.0, -10.0])
    cost = forbid_between(9, 10, penalty=penalty)
    order = order_sweeps(ends, start, end, cost=cost)
    check_order(order, 20)
    sequence = [i for i, _ in order]
    assert all({a, b} != {9, 10} for a, b in zip(sequence, sequence[1:]))
    assert sweep_connection_length(order, ends, start, end, cost=cost) < 1e6


def random_sweeps(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    a = rng.random((n, 2)) * 1000
    angle = rng.random(n) * np.pi
    b = a + np.column_stack([np.cos(angle), np.sin(angle)]) * (20 + 80 * rng.random(n))[:, None]
    return np.stack([a, b], axis=1)


def test_random_sweeps_each_flown_once_and_polish_helps():
    ends = random_sweeps(60, seed=4)
    home = np.array([500.0, -50.0])
    raw = order_sweeps(ends, home, home, polish=False)
    polished = order_sweeps(ends, home, home)
    check_order(raw, 60)
    check_order(polished, 60)
    raw_len = sweep_connection_length(raw, ends, home, home)
    assert sweep_connection_length(polished, ends, home, home) <= raw_len
    greedy = greedy_sweeps(ends, home, home)
    check_order(greedy, 60)
    assert raw_len < sweep_connection_length(greedy, ends, home, home)
    assert order_sweeps(ends, home, home) == polished  # deterministic


def test_long_routes_use_neighbour_list_two_opt(monkeypatch):
    """Past ``_DENSE_TWO_OPT`` sweeps 2-opt only tries neighbour-list moves: about as short as the
    all-moves 2-opt, never longer than its input, deterministic, and asymmetric costs still work."""
    n = 360
    assert n > sequence._DENSE_TWO_OPT
    ends = random_sweeps(n, seed=8)
    home = np.array([500.0, -50.0])
    start = greedy_sweeps(ends, home, home)
    sparse = polish_sweeps(start, ends, home, home)
    check_order(sparse, n)
    assert polish_sweeps(start, ends, home, home) == sparse
    sparse_len = sweep_connection_length(sparse, ends, home, home)
    assert sparse_len < sweep_connection_length(start, ends, home, home)
    monkeypatch.setattr(sequence, "_DENSE_TWO_OPT", 10**9)
    monkeypatch.setattr(sequence, "_SPARSE_SWEEPS", 10**9)  # all-moves 2-opt needs the matrix
    dense_len = sweep_connection_length(polish_sweeps(start, ends, home, home), ends, home, home)
    assert sparse_len <= 1.015 * dense_len
    monkeypatch.undo()

    def uphill(a, b):  # climbing costs double: asymmetric
        d = np.hypot(*(b - a).T)
        return d + np.maximum(b[:, 1] - a[:, 1], 0.0)

    asym = polish_sweeps(start, ends, home, home, cost=uphill)
    check_order(asym, n)
    before = sweep_connection_length(start, ends, home, home, cost=uphill)
    assert sweep_connection_length(asym, ends, home, home, cost=uphill) < before


# ---- large sweep problems: no (2N)² matrices ---------------------------------------------------


@pytest.fixture
def no_dense_matrix(monkeypatch):
    """Fail if anything builds the dense (2N+2)² cost matrix."""

    def refuse(*args, **kwargs):
        raise AssertionError("dense cost matrix built on the sparse path")

    monkeypatch.setattr(sequence, "_sweep_costs", refuse)


def test_large_instances_take_the_sparse_path(no_dense_matrix, monkeypatch):
    n = 400
    monkeypatch.setattr(sequence, "_SPARSE_SWEEPS", 300)
    ends = random_sweeps(n, seed=12)
    home = np.array([500.0, -50.0])
    params = AcoParams(iterations=5)
    order = order_sweeps(ends, home, home, params)
    check_order(order, n)  # every sweep exactly once
    assert order_sweeps(ends, home, home, params) == order  # deterministic
    greedy = greedy_sweeps(ends, home, home)
    check_order(greedy, n)
    length = sweep_connection_length(order, ends, home, home)
    assert length <= sweep_connection_length(greedy, ends, home, home)
    assert polish_sweeps(order, ends, home, home) == order  # already polished to convergence


@pytest.mark.parametrize("sparse_from", [300, 10**9])  # costs on demand, or the dense matrix
def test_a_long_polished_route_has_no_improving_or_opt_move_left(monkeypatch, sparse_from):
    """Long routes re-find each or-opt move on the current route instead of skipping those whose
    span overlaps an applied one: the result must still be or-opt optimal."""
    monkeypatch.setattr(sequence, "_SPARSE_SWEEPS", sparse_from)
    n = 420
    assert n > sequence._DENSE_TWO_OPT  # the long-route polish
    ends = random_sweeps(n, seed=5)
    home = np.array([500.0, -50.0])
    order = polish_sweeps(greedy_sweeps(ends, home, home), ends, home, home)
    check_order(order, n)
    nodes = sequence._sweep_nodes(ends, home, home)
    c = (sequence._LazyCosts(nodes, None) if sparse_from == 300
         else sequence._sweep_costs(ends, home, home, None))  # fmt: skip
    entries = sequence._entries_from_order(order, n)
    nbrs = c.neighbours() if sparse_from == 300 else sequence._neighbours(c, 2 * n, 2 * n + 1)
    typical = c.typical if sparse_from == 300 else sequence._typical(c)
    delta, *_ = sequence._or_opt_candidates(
        entries, entries ^ 1, 2 * n, 2 * n + 1, c, sequence._REL_TOL * typical, nbrs
    )
    assert delta.size == 0


@pytest.mark.parametrize("sparse_from", [300, 10**9])  # costs on demand, or the dense matrix
def test_a_long_polished_route_has_no_improving_two_opt_move_left(monkeypatch, sparse_from):
    """The long-route 2-opt applies a pass's moves by their end nodes, wherever earlier moves of
    the pass have shifted them: the route must still end 2-opt optimal over the neighbour
    lists, and shorter than the nearest-neighbour start."""
    monkeypatch.setattr(sequence, "_SPARSE_SWEEPS", sparse_from)
    n = 420
    ends = random_sweeps(n, seed=9)
    home = np.array([500.0, -50.0])
    greedy = greedy_sweeps(ends, home, home)
    order = polish_sweeps(greedy, ends, home, home)
    check_order(order, n)
    assert sweep_connection_length(order, ends, home, home) < 0.95 * sweep_connection_length(
        greedy, ends, home, home
    )
    nodes = sequence._sweep_nodes(ends, home, home)
    c = (sequence._LazyCosts(nodes, None) if sparse_from == 300
         else sequence._sweep_costs(ends, home, home, None))  # fmt: skip
    nbrs = (c.neighbours() if sparse_from == 300
            else sequence._neighbours(c, 2 * n, 2 * n + 1, sequence._TWO_OPT_NEIGHBOURS, True))
    typical = c.typical if sparse_from == 300 else sequence._typical(c)
    entries = sequence._entries_from_order(order, n)
    y, x = entries.copy(), entries ^ 1
    moves, _ = sequence._sparse_two_opt_pass(
        y, x, 2 * n, 2 * n + 1, c, sequence._REL_TOL * typical, nbrs, True
    )
    assert moves == 0


def test_greedy_polished_sweeps_is_the_polished_nearest_neighbour_route(monkeypatch):
    """One cost table for both steps gives the route of the two calls."""
    monkeypatch.setattr(sequence, "_SPARSE_SWEEPS", 300)
    ends = random_sweeps(450, seed=4)
    home = np.array([500.0, -50.0])
    two_calls = polish_sweeps(greedy_sweeps(ends, home, home), ends, home, home)
    assert greedy_polished_sweeps(ends, home, home) == two_calls


def test_sparse_path_is_as_good_as_the_dense_one(monkeypatch):
    """Same instance, same seeds: the two paths make different random choices (their fallbacks
    sample differently), so single runs differ by a few per cent either way; the mean over seeds
    and the deterministic polish of the same route agree."""
    n = 400
    ends = random_sweeps(n, seed=3)
    home = np.array([500.0, -50.0])

    def lengths() -> tuple[float, float]:
        runs = [order_sweeps(ends, home, home, AcoParams(iterations=5, seed=s)) for s in range(4)]
        aco = np.mean([sweep_connection_length(o, ends, home, home) for o in runs])
        polished = polish_sweeps(greedy_sweeps(ends, home, home), ends, home, home)
        return float(aco), sweep_connection_length(polished, ends, home, home)

    monkeypatch.setattr(sequence, "_SPARSE_SWEEPS", 300)
    sparse_aco, sparse_polish = lengths()
    monkeypatch.setattr(sequence, "_SPARSE_SWEEPS", 10**9)
    dense_aco, dense_polish = lengths()
    assert sparse_aco <= 1.01 * dense_aco
    assert sparse_polish <= 1.01 * dense_polish


def test_sparse_path_calls_the_cost_only_on_the_pairs_it_needs():
    n = 1000
    assert n > sequence._SPARSE_SWEEPS
    ends = lawnmower(n)
    start, end = np.array([0.0, -10.0]), np.array([10.0 * (n - 1), -10.0])
    forbid = forbid_between(150, 151)
    calls: list[int] = []

    def cost(exits: np.ndarray, entries: np.ndarray) -> np.ndarray:
        calls.append(len(exits))
        return forbid(exits, entries)

    order = order_sweeps(ends, start, end, AcoParams(iterations=3), cost=cost)
    check_order(order, n)
    sequence_ = [i for i, _ in order]
    assert all({a, b} != {150, 151} for a, b in zip(sequence_, sequence_[1:]))
    assert sweep_connection_length(order, ends, start, end, cost=cost) < 1e6
    assert max(calls) < (2 * n + 1) ** 2 / 10  # never all pairs at once
    assert sum(calls) < (2 * n + 1) ** 2  # nor in pieces


def test_sparse_path_with_asymmetric_costs_and_forced_threshold(monkeypatch):
    # A small instance forced onto the sparse path (3-D ends: test_three_dimensional_sweep_ends).
    monkeypatch.setattr(sequence, "_SPARSE_SWEEPS", 0)

    def uphill(a, b):
        d = np.sqrt(((b - a) ** 2).sum(axis=1))
        return d + np.maximum(b[:, 1] - a[:, 1], 0.0)

    ends = random_sweeps(40, seed=6)
    home = np.array([500.0, -50.0])
    greedy = greedy_sweeps(ends, home, home, cost=uphill)
    check_order(greedy, 40)
    order = order_sweeps(ends, home, home, AcoParams(iterations=5), cost=uphill)
    check_order(order, 40)
    before = sweep_connection_length(greedy, ends, home, home, cost=uphill)
    assert sweep_connection_length(order, ends, home, home, cost=uphill) < before


def test_nearest_matches_a_brute_force_sort():
    rng = np.random.default_rng(7)
    clouds = [
        rng.random((300, 2)) * 1000,
        rng.random((200, 3)) * 100,
        np.repeat(rng.random((40, 2)), 5, axis=0),  # coincident points: ties by index
        np.column_stack([np.arange(150.0), np.zeros(150)]),  # on a line
        np.vstack([rng.random((200, 2)) * 10, rng.random((10, 2)) * 1e5]),  # a dense cluster
        np.zeros((6, 2)),
    ]
    for points in clouds:
        d = distances(points)
        for k in (1, 4, 27, 52):
            expected = np.lexsort((np.broadcast_to(np.arange(len(points)), d.shape), d), axis=-1)
            assert np.array_equal(sequence._nearest(points, k), expected[:, :k])


def test_smallest_matches_a_stable_argsort():
    rng = np.random.default_rng(5)
    for _ in range(100):
        rows, cols = rng.integers(1, 20), rng.integers(2, 30)
        k = int(rng.integers(1, cols + 1))
        key = rng.integers(0, 4, (rows, cols)).astype(float)  # many ties
        key[rng.random((rows, cols)) < 0.2] = np.inf
        expected = np.argsort(key, axis=1, kind="stable")[:, :k]
        assert np.array_equal(sequence._smallest(key, k), expected)


def test_polish_sweeps_flips_a_single_sweep():
    ends = lawnmower(6)
    start, end = np.array([0.0, -10.0]), np.array([50.0, -10.0])
    serpentine = [(i, i % 2 == 1) for i in range(6)]
    wrong = list(serpentine)
    wrong[2] = (2, True)  # sweep 2 flown the wrong way
    assert polish_sweeps(wrong, ends, start, end) == serpentine


def test_sweep_edge_cases():
    start, end = np.array([0.0, 0.0]), np.array([0.0, 0.0])
    assert order_sweeps(np.zeros((0, 2, 2)), start, end) == []
    one = np.array([[[0.0, 100.0], [0.0, 10.0]]])  # end 1 is nearer home
    assert order_sweeps(one, start, end) == [(0, True)]
    with pytest.raises(ValueError):
        order_sweeps(np.zeros((3, 3, 2)), start, end)
    with pytest.raises(ValueError):
        order_sweeps(lawnmower(3), np.zeros(3), end)
    with pytest.raises(ValueError):
        sweep_connection_length([(0, False), (0, True)], lawnmower(2), start, end)


# ---- Zamboni --------------------------------------------------------------------------------


def test_zamboni_example():
    assert zamboni_order(10, 2) == [0, 3, 1, 4, 2, 5, 8, 6, 9, 7]
    assert zamboni_order(5, 1) == [0, 1, 2, 3, 4]


@pytest.mark.parametrize("gap", [1, 2, 3, 4, 5])
def test_zamboni_turns_span_at_least_the_gap(gap):
    for n in range(0, 160):
        order = zamboni_order(n, gap)
        assert sorted(order) == list(range(n))
        steps = np.abs(np.diff(order))
        if gap > 1 and n >= 2 * gap:
            assert steps.min() >= gap, (n, order)
            assert steps.max() <= 2 * gap + 1, (n, order)
        if n >= 10 * gap * gap:  # long fields: nearly every turn spans exactly g
            assert steps.mean() <= gap + 0.15, (n, order)


def test_zamboni_small_fields_do_their_best():
    # Fewer than 2g sweeps: some turn must be narrower than g; every sweep still flown once.
    for gap in (3, 4):
        for n in range(3, 2 * gap):
            order = zamboni_order(n, gap)
            assert sorted(order) == list(range(n))
            assert np.abs(np.diff(order)).min() >= 1


def test_zamboni_gap_from_turn_radius():
    assert zamboni_gap(50.0, 40.0) == 3  # a 100 m U-turn over 40 m sweeps
    assert zamboni_gap(40.0, 40.0) == 2
    assert zamboni_gap(0.0, 40.0) == 1
