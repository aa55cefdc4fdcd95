"""Visiting sequence (paper §3.5): the ant colony, the local search, the orderers, Zamboni.

Points to visit (a TSP's cities) are sweeps whose two ends coincide; every test goes through
the stage's public values (SequenceProblem in, SweepOrder out) and parameters.
"""

import math

import numpy as np
import pytest

from mavplan.planning.sequence import (
    AcoParams,
    AntColony,
    DefaultOrderer,
    LocalSearchParams,
    NearestNeighbour,
    SequenceProblem,
    SweepOrder,
    Zamboni,
    connection_length,
    k_nearest,
    polish,
    serpentine,
    zamboni_gap,
    zamboni_order,
)
from mavplan.planning.sequence.nearest import smallest

# Neighbour lists as long as any route here: the polish then tries every move.
EVERY_MOVE = LocalSearchParams(neighbours=10_000, or_opt_neighbours=10_000)


def distances(points: np.ndarray) -> np.ndarray:
    return np.sqrt(((points[:, None, :] - points[None, :, :]) ** 2).sum(axis=-1))


def cities(points: np.ndarray, start=None, end=None, cost=None) -> SequenceProblem:
    """Points as zero-length sweeps; the route starts and ends at ``start`` / ``end``."""
    p = np.asarray(points, float)
    s = p[0] if start is None else np.asarray(start, float)
    return SequenceProblem(np.stack([p, p], axis=1), s, s if end is None else end, cost)


def lawnmower(n: int = 20, spacing: float = 10.0, length: float = 100.0) -> np.ndarray:
    """n parallel north-south sweeps, ``spacing`` apart; end 0 is the south end."""
    x = spacing * np.arange(n)
    return np.stack(
        [np.column_stack([x, np.zeros(n)]), np.column_stack([x, np.full(n, length)])], axis=1
    )


def random_sweeps(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    a = rng.random((n, 2)) * 1000
    angle = rng.random(n) * np.pi
    b = a + np.column_stack([np.cos(angle), np.sin(angle)]) * (20 + 80 * rng.random(n))[:, None]
    return np.stack([a, b], axis=1)


HOME = np.array([500.0, -50.0])


def check_order(order: SweepOrder, n: int) -> None:
    assert sorted(order.index) == list(range(n))
    assert all(isinstance(flip, bool) for flip in order.reversed)


def length(order: SweepOrder, problem: SequenceProblem) -> float:
    return connection_length(order, problem)


def best_move_gain(order: SweepOrder, problem: SequenceProblem) -> tuple[float, float]:
    """Brute force over a dense cost matrix: the largest cost decrease of any single 2-opt
    move (a run of sweeps reversed, each flown the other way) and of any or-opt move (a block
    of 1-3 sweeps moved elsewhere, as it is or reversed)."""
    nodes = problem.nodes
    m = len(nodes)
    a, b = np.repeat(np.arange(m), m), np.tile(np.arange(m), m)
    if problem.cost is None:
        c = np.sqrt(((nodes[a] - nodes[b]) ** 2).sum(axis=1)).reshape(m, m)
    else:
        c = np.asarray(problem.cost(nodes[a], nodes[b]), float).reshape(m, m)
    start, end = m - 2, m - 1

    def costs(routes: list[list[int]]) -> np.ndarray:
        e = np.asarray(routes)
        rows = np.column_stack([np.full(len(e), start), e ^ 1])
        cols = np.column_stack([e, np.full(len(e), end)])
        return c[rows, cols].sum(axis=1)

    route = order.entries.tolist()
    base = float(costs([route])[0])
    n = len(route)
    reversals = [route[:i] + [e ^ 1 for e in reversed(route[i:j])] + route[j:]
                 for i in range(n) for j in range(i + 1, n + 1)]  # fmt: skip
    moves = []
    for size in (1, 2, 3):
        for i in range(n - size + 1):
            block, rest = route[i : i + size], route[:i] + route[i + size :]
            for turned in (block, [e ^ 1 for e in reversed(block)]):
                moves += [rest[:g] + turned + rest[g:] for g in range(len(rest) + 1)]
    return base - float(costs(reversals).min()), base - float(costs(moves).min())


# ---- the values -------------------------------------------------------------------------------


def test_a_sweep_order_applies_to_the_sweeps_and_round_trips():
    order = SweepOrder.from_pairs([(2, False), (0, True), (1, False)])
    assert order.apply([("a", "A"), ("b", "B"), ("c", "C")]) == [("c", "C"), ("A", "a"), ("b", "B")]
    assert SweepOrder.from_entries(order.entries) == order
    assert order.pairs() == [(2, False), (0, True), (1, False)]
    with pytest.raises(ValueError):
        SweepOrder((0, 1), (False,))


def test_bad_problems_and_parameters_are_refused():
    start = np.zeros(2)
    with pytest.raises(ValueError):
        SequenceProblem(np.zeros((3, 3, 2)), start, start)  # three "ends" per sweep
    with pytest.raises(ValueError):
        SequenceProblem(lawnmower(3), np.zeros(3), start)  # 3-D start, 2-D sweeps
    with pytest.raises(ValueError):
        SequenceProblem(np.full((2, 2, 2), np.nan), start, start)
    with pytest.raises(ValueError):
        SequenceProblem(lawnmower(3), start, start, bands=(2, 2))  # more band sweeps than sweeps
    for bad in ({"rho": 0.0}, {"rho": 1.5}, {"ants": 0}, {"iterations": 0}, {"deposit": 0.0}):
        with pytest.raises(ValueError):
            AcoParams(**bad)
    with pytest.raises(ValueError):
        LocalSearchParams(neighbours=0)
    problem = SequenceProblem(lawnmower(3), start, start)
    with pytest.raises(ValueError):
        connection_length(SweepOrder.from_pairs([(0, False), (0, True), (1, False)]), problem)
    for bad_cost in (lambda a, b: np.full(len(a), np.nan), lambda a, b: -np.ones(len(a))):
        with pytest.raises(ValueError):
            AntColony().order(SequenceProblem(lawnmower(3), start, start, bad_cost))


# ---- the ant colony ---------------------------------------------------------------------------


def test_points_on_a_circle_give_the_regular_polygon():
    n = 30
    theta = 2 * np.pi * np.arange(n) / n
    ring = np.column_stack([np.cos(theta), np.sin(theta)])
    shuffled = ring[1:][np.random.default_rng(3).permutation(n - 1)]
    problem = cities(shuffled, start=ring[0])
    order = AntColony().order(problem)
    check_order(order, n - 1)
    assert length(order, problem) == pytest.approx(n * 2 * math.sin(math.pi / n), rel=1e-9)


def test_random_50_cities_within_5_percent_of_a_converged_polish():
    problem = cities(np.random.default_rng(11).random((50, 2)) * 1000.0)
    reference = NearestNeighbour(EVERY_MOVE).order(problem)
    assert max(best_move_gain(reference, problem)) < 1e-6  # the reference really is converged
    order = AntColony(AcoParams(seed=0)).order(problem)
    check_order(order, 50)
    assert length(order, problem) <= 1.05 * length(reference, problem)


def test_same_seed_same_order_and_seeds_matter():
    problem = cities(np.random.default_rng(5).random((50, 2)) * 1000.0)
    params = AcoParams(seed=7, iterations=10)
    first = AntColony(params).order(problem)
    assert AntColony(params).order(problem) == first
    others = [AntColony(AcoParams(seed=s, iterations=10)).order(problem) for s in range(1, 6)]
    assert any(o != first for o in others)


def test_exact_eq3_without_candidate_lists_also_works():
    problem = cities(np.random.default_rng(2).random((40, 2)) * 1000.0)
    reference = NearestNeighbour(EVERY_MOVE).order(problem)
    order = AntColony(AcoParams(candidates=0)).order(problem)
    check_order(order, 40)
    assert length(order, problem) <= 1.05 * length(reference, problem)


def test_candidate_lists_lose_nothing_against_the_exact_eq3():
    """The ants' candidate lists (the default) against Eq. 3 over all ends: as short on the
    mean over seeds (single runs differ by a few per cent either way)."""
    problem = SequenceProblem(random_sweeps(150, seed=3), HOME, HOME)

    def mean_length(candidates: int) -> float:
        runs = [AntColony(AcoParams(iterations=5, seed=s, candidates=candidates)).order(problem)
                for s in range(4)]  # fmt: skip
        return float(np.mean([length(o, problem) for o in runs]))

    assert mean_length(24) <= 1.02 * mean_length(0)


def directed_cycle(n: int, seed: int):
    """Cities 0..n-1 on the x axis (city k at x = k); a connection costs 1 along one directed
    cycle through all of them and 10 otherwise, so the cheap direction is the only cheap one."""
    succ = np.empty(n, int)
    perm = np.random.default_rng(seed).permutation(n)
    succ[perm] = np.roll(perm, -1)

    def cost(exits: np.ndarray, entries: np.ndarray) -> np.ndarray:
        a, b = np.round(exits[:, 0]).astype(int), np.round(entries[:, 0]).astype(int)
        return np.where(succ[a] == b, 1.0, 10.0)

    points = np.column_stack([np.arange(n, dtype=float), np.zeros(n)])
    return cities(points[1:], start=points[0], cost=cost)


def test_asymmetric_costs_follow_the_cheap_direction():
    problem = directed_cycle(25, seed=4)
    assert length(AntColony().order(problem), problem) == pytest.approx(25)
    assert length(DefaultOrderer().order(problem), problem) == pytest.approx(25)


@pytest.mark.parametrize("n", [0, 1, 2, 3, 4])
def test_tiny_instances(n):
    problem = SequenceProblem(random_sweeps(n, seed=1), HOME, HOME)
    for orderer in (AntColony(), DefaultOrderer(), NearestNeighbour(), Zamboni(2)):
        check_order(orderer.order(problem), n)


# ---- the local search -------------------------------------------------------------------------


def test_two_opt_converges_keeps_start_and_end_and_is_idempotent():
    problem = SequenceProblem(random_sweeps(40, seed=21), HOME, np.array([900.0, 1100.0]))
    rng = np.random.default_rng(0)
    shuffled = SweepOrder.from_pairs([(int(i), bool(rng.random() < 0.5))
                                      for i in rng.permutation(40)])  # fmt: skip
    params = LocalSearchParams(or_opt=False, neighbours=10_000)
    order = polish(shuffled, problem, params)
    check_order(order, 40)
    assert length(order, problem) < length(shuffled, problem)
    assert best_move_gain(order, problem)[0] < 1e-6
    assert polish(order, problem, params) == order  # deterministic, idempotent


def test_or_opt_moves_a_misplaced_point():
    # Points along a line visited out of order: moving point 2 back into place is one or-opt move.
    x = np.array([1.0, 3.0, 4.0, 2.0, 5.0, 6.0])
    problem = cities(np.column_stack([x, np.zeros_like(x)]), start=(0.0, 0.0), end=(7.0, 0.0))
    identity = SweepOrder(tuple(range(6)), (False,) * 6)
    better = polish(identity, problem, LocalSearchParams(two_opt=False))
    check_order(better, 6)
    assert length(better, problem) == pytest.approx(7.0)


def test_polishing_never_lengthens_even_with_asymmetric_costs():
    n = 40
    table = np.random.default_rng(9).random((n + 1, n + 1)) * 100

    def cost(exits: np.ndarray, entries: np.ndarray) -> np.ndarray:
        return table[np.round(exits[:, 0]).astype(int), np.round(entries[:, 0]).astype(int)]

    points = np.column_stack([np.arange(n + 1, dtype=float), np.zeros(n + 1)])
    problem = cities(points[1:], start=points[0], cost=cost)
    start = SweepOrder(tuple(np.random.default_rng(1).permutation(n).tolist()), (False,) * n)
    for params in (LocalSearchParams(or_opt=False), LocalSearchParams(two_opt=False),
                   LocalSearchParams(), EVERY_MOVE):  # fmt: skip
        polished = polish(start, problem, params)
        check_order(polished, n)
        assert length(polished, problem) <= length(start, problem) + 1e-9
    # Every move tried: no single improving 2-opt or or-opt move is left (gains are exact).
    assert max(best_move_gain(polish(start, problem, EVERY_MOVE), problem)) < 1e-6


def test_a_polished_route_has_no_improving_move_left():
    """With lists as long as the route, the polished colony route is 2-opt and or-opt optimal
    (checked by brute force), and never longer than the colony's."""
    problem = SequenceProblem(random_sweeps(45, seed=33), HOME, HOME)
    raw = AntColony(AcoParams(iterations=10)).order(problem)
    polished = AntColony(AcoParams(iterations=10), EVERY_MOVE).order(problem)
    check_order(polished, 45)
    assert length(polished, problem) <= length(raw, problem)
    two, orr = best_move_gain(polished, problem)
    assert two < 1e-6 and orr < 1e-6


def test_polish_flips_a_single_sweep():
    problem = SequenceProblem(lawnmower(6), np.array([0.0, -10.0]), np.array([50.0, -10.0]))
    serpent = [(i, i % 2 == 1) for i in range(6)]
    wrong = list(serpent)
    wrong[2] = (2, True)  # sweep 2 flown the wrong way
    assert polish(SweepOrder.from_pairs(wrong), problem).pairs() == serpent


def test_long_routes_are_polished_about_as_well_over_neighbour_lists():
    """The default neighbour lists (24 nearest) against every 2-opt move: about as short, never
    longer than the start, deterministic; a full pass after the polish finds nothing (the
    don't-look passes and the moves applied by their end nodes leave a local optimum)."""
    n = 360
    problem = SequenceProblem(random_sweeps(n, seed=8), HOME, HOME)
    start = NearestNeighbour(polish=None).order(problem)
    order = polish(start, problem)
    check_order(order, n)
    assert polish(start, problem) == order
    assert polish(order, problem) == order
    assert length(order, problem) < length(start, problem)
    every_two_opt = polish(start, problem, LocalSearchParams(neighbours=10_000))
    assert length(order, problem) <= 1.02 * length(every_two_opt, problem)

    def uphill(a, b):  # climbing costs double: asymmetric
        return np.hypot(*(b - a).T) + np.maximum(b[:, 1] - a[:, 1], 0.0)

    hilly = SequenceProblem(problem.ends, HOME, HOME, uphill)
    asym = polish(start, hilly)
    check_order(asym, n)
    assert length(asym, hilly) < length(start, hilly)
    assert polish(asym, hilly) == asym


# ---- sweep orders -----------------------------------------------------------------------------


def test_lawnmower_field_is_flown_as_a_serpentine():
    problem = SequenceProblem(lawnmower(20), np.array([0.0, -10.0]), np.array([190.0, -10.0]))
    for orderer in (AntColony(), DefaultOrderer(), NearestNeighbour(),
                    AntColony(AcoParams(candidates=0, ants=1, iterations=3))):  # fmt: skip
        order = orderer.order(problem)
        check_order(order, 20)
        # 10 m from p to sweep 0, 19 turns of 10 m, 10 m from sweep 19 to q: the lower bound.
        assert length(order, problem) == pytest.approx(210.0, rel=1e-9)
        assert order.pairs() == [(i, i % 2 == 1) for i in range(20)]


def test_start_and_end_are_honoured():
    # p south-east, q north-west
    problem = SequenceProblem(lawnmower(21), np.array([200.0, -10.0]), np.array([0.0, 110.0]))
    order = DefaultOrderer().order(problem)
    check_order(order, 21)
    assert order.pairs()[0] == (20, False)  # entered at its south end, next to p
    assert order.pairs()[-1] == (0, False)  # left at its north end, next to q
    assert length(order, problem) == pytest.approx(220.0)


@pytest.mark.parametrize("with_cost", [False, True])
def test_three_dimensional_sweep_ends(with_cost):
    ends = np.concatenate([lawnmower(12), np.full((12, 2, 1), 60.0)], axis=2)
    cost = (lambda a, b: np.sqrt(((b - a) ** 2).sum(axis=1))) if with_cost else None
    problem = SequenceProblem(ends, np.zeros(3), np.array([110.0, 0.0, 0.0]), cost)
    for orderer in (DefaultOrderer(), NearestNeighbour()):
        order = orderer.order(problem)
        check_order(order, 12)
        assert length(order, problem) == pytest.approx(60 + 11 * 10 + 60)


def forbid_between(sweep_a: int, sweep_b: int, spacing: float = 10.0, penalty: float = 1e9):
    """Euclidean connections, except any between sweeps a and b costs ``penalty``."""

    def cost(exits: np.ndarray, entries: np.ndarray) -> np.ndarray:
        d = np.sqrt(((exits - entries) ** 2).sum(axis=-1))
        on_field = (exits[:, 1] >= 0) & (entries[:, 1] >= 0)  # not p or q
        sa, sb = np.round(exits[:, 0] / spacing), np.round(entries[:, 0] / spacing)
        bad = on_field & (((sa == sweep_a) & (sb == sweep_b)) | ((sa == sweep_b) & (sb == sweep_a)))
        return np.where(bad, penalty, d)

    return cost


def flies_between(order: SweepOrder, a: int, b: int) -> bool:
    return any({p, q} == {a, b} for p, q in zip(order.index, order.index[1:]))


@pytest.mark.parametrize("penalty", [1e9, np.inf])
def test_a_forbidden_connection_is_avoided(penalty):
    problem = SequenceProblem(lawnmower(20), np.array([0.0, -10.0]), np.array([190.0, -10.0]),
                              forbid_between(9, 10, penalty=penalty))  # fmt: skip
    for orderer in (AntColony(), DefaultOrderer()):
        order = orderer.order(problem)
        check_order(order, 20)
        assert not flies_between(order, 9, 10)
        assert length(order, problem) < 1e6


def test_random_sweeps_each_flown_once_and_polish_helps():
    problem = SequenceProblem(random_sweeps(60, seed=4), HOME, HOME)
    raw = AntColony().order(problem)
    polished = AntColony(polish=LocalSearchParams()).order(problem)
    check_order(raw, 60)
    check_order(polished, 60)
    assert length(polished, problem) <= length(raw, problem)
    greedy = NearestNeighbour(polish=None).order(problem)
    check_order(greedy, 60)
    assert length(raw, problem) < length(greedy, problem)
    assert AntColony(polish=LocalSearchParams()).order(problem) == polished  # deterministic


def test_large_instances_are_deterministic_and_beat_the_greedy_route():
    problem = SequenceProblem(random_sweeps(400, seed=12), HOME, HOME)
    orderer = AntColony(AcoParams(iterations=5), LocalSearchParams())
    order = orderer.order(problem)
    check_order(order, 400)
    assert orderer.order(problem) == order
    greedy = NearestNeighbour(polish=None).order(problem)
    assert length(order, problem) <= length(greedy, problem)
    assert polish(order, problem) == order  # already polished to convergence


def test_the_polished_greedy_orderer_is_the_greedy_route_polished():
    problem = SequenceProblem(random_sweeps(450, seed=4), HOME, HOME)
    two_steps = polish(NearestNeighbour(polish=None).order(problem), problem)
    assert NearestNeighbour().order(problem) == two_steps


def test_the_default_orderer_switches_to_the_greedy_start_past_its_threshold():
    problem = SequenceProblem(random_sweeps(120, seed=7), HOME, HOME)
    assert DefaultOrderer(aco_max_sweeps=100).order(problem) == NearestNeighbour().order(problem)
    budget = DefaultOrderer(aco_budget=1200)  # 1200 / 120 sweeps: 10 iterations
    assert budget.iterations(120) == 10
    colony = AntColony(AcoParams(iterations=10), LocalSearchParams()).order(problem)
    assert budget.order(problem) == colony
    assert DefaultOrderer(aco_budget=12).iterations(120) == 3  # never below min_iterations


def test_the_cost_is_called_only_on_the_pairs_needed():
    n = 1000
    forbid = forbid_between(150, 151)
    calls: list[int] = []

    def cost(exits: np.ndarray, entries: np.ndarray) -> np.ndarray:
        calls.append(len(exits))
        return forbid(exits, entries)

    problem = SequenceProblem(lawnmower(n), np.array([0.0, -10.0]),
                              np.array([10.0 * (n - 1), -10.0]), cost)  # fmt: skip
    order = AntColony(AcoParams(iterations=3), LocalSearchParams()).order(problem)
    check_order(order, n)
    assert not flies_between(order, 150, 151)
    assert length(order, problem) < 1e6
    assert max(calls) < (2 * n + 1) ** 2 / 10  # never all pairs at once
    assert sum(calls) < (2 * n + 1) ** 2  # nor in pieces


def test_asymmetric_costs_on_sweeps():
    def uphill(a, b):
        return np.sqrt(((b - a) ** 2).sum(axis=1)) + np.maximum(b[:, 1] - a[:, 1], 0.0)

    problem = SequenceProblem(random_sweeps(40, seed=6), HOME, HOME, uphill)
    greedy = NearestNeighbour(polish=None).order(problem)
    check_order(greedy, 40)
    order = AntColony(AcoParams(iterations=5), LocalSearchParams()).order(problem)
    check_order(order, 40)
    assert length(order, problem) < length(greedy, problem)


def test_sweep_edge_cases():
    start = np.zeros(2)
    empty = SequenceProblem(np.zeros((0, 2, 2)), start, start)
    assert AntColony().order(empty) == SweepOrder((), ())
    one = SequenceProblem(np.array([[[0.0, 100.0], [0.0, 10.0]]]), start, start)
    assert AntColony().order(one).pairs() == [(0, True)]  # end 1 is nearer home
    assert NearestNeighbour().order(one).pairs() == [(0, True)]


# ---- nearest neighbours -----------------------------------------------------------------------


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
            assert np.array_equal(k_nearest(points, k), expected[:, :k])


def test_smallest_matches_a_stable_argsort():
    rng = np.random.default_rng(5)
    for _ in range(100):
        rows, cols = rng.integers(1, 20), rng.integers(2, 30)
        k = int(rng.integers(1, cols + 1))
        key = rng.integers(0, 4, (rows, cols)).astype(float)  # many ties
        key[rng.random((rows, cols)) < 0.2] = np.inf
        expected = np.argsort(key, axis=1, kind="stable")[:, :k]
        assert np.array_equal(smallest(key, k), expected)


# ---- Zamboni and serpentine -------------------------------------------------------------------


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


def test_the_zamboni_orderer_flies_band_lines_in_the_gap_pattern_then_the_rest():
    # Ten band lines, the third with a second sweep, and two completion sweeps after them.
    sizes = (1, 1, 2, 1, 1, 1, 1, 1, 1, 1)
    ends = np.zeros((sum(sizes) + 2, 2, 2))
    problem = SequenceProblem(ends, np.zeros(2), np.zeros(2), bands=sizes)
    order = Zamboni(gap=2).order(problem)
    firsts = [0, 1, 2, 4, 5, 6, 7, 8, 9, 10]  # the first sweep of each band line
    assert list(order.index[:10]) == [firsts[i] for i in zamboni_order(10, 2)]
    assert list(order.index[10:]) == [3, 11, 12]
    assert order.reversed == tuple(k % 2 == 1 for k in range(10)) + (False, True, False)


def test_serpentine_alternates_band_directions_and_skips_empty_bands():
    a, b, c = ((0, 0), (0, 9)), ((5, 0), (5, 4)), ((5, 6), (5, 9))
    d = ((10, 0), (10, 9))
    assert serpentine([[a], [], [b, c], [d]]) == [a, (c[1], c[0]), (b[1], b[0]), d]
