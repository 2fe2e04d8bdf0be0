import numpy as np
import pygmo as pg
import pytest
from railmdo.mdo.ga import BinaryGA


class Counting:
    def __init__(self, scale=1.0, shift=0.0):
        self.scale, self.shift = scale, shift
        self.seen: list[tuple] = []

    def fitness(self, x):
        self.seen.append(tuple(x))
        return [self.scale * float(np.sum((x - 0.3) ** 2)) + self.shift]

    def get_bounds(self):
        return ([0.0] * 3, [1.0] * 3)


def initial_population():
    return BinaryGA(bits=6).snap(np.random.default_rng(1).random((12, 3)), [0, 0, 0], [1, 1, 1])


def run(problem, seed=5, gens=15, **kw):
    """Evolve; return the population, the GA and the problem the population evaluated.

    pygmo copies a problem into a population: the designs evaluated are recorded in
    ``pop.problem``, not in the object passed in.
    """
    ga = BinaryGA(gen=gens, bits=6, seed=seed, **kw)
    algo = pg.algorithm(ga)
    pop = pg.population(pg.problem(problem), 0)
    for x in initial_population():
        pop.push_back(x)
    pop = algo.evolve(pop)
    return pop, algo.extract(BinaryGA), pop.problem.extract(type(problem))


def test_encode_decode_round_trip_on_the_grid():
    ga = BinaryGA(bits=[3, 7])
    lb, ub = np.array([0.0, -2.0]), np.array([1.0, 2.0])
    x = ga.snap(np.random.default_rng(0).uniform(lb, ub, (20, 2)), lb, ub)
    np.testing.assert_array_equal(ga.decode(ga.encode(x, lb, ub), lb, ub), x)
    levels = (x[:, 0] - lb[0]) / (ub[0] - lb[0]) * 7
    np.testing.assert_allclose(levels, np.rint(levels), atol=1e-12)
    assert ga.encode(x, lb, ub).shape == (20, 10)


def test_look_up_table_never_evaluates_a_string_twice():
    pop, ga, prob = run(Counting())
    assert len(prob.seen) > len(initial_population())  # new strings were evaluated ...
    assert len(prob.seen) == len(set(prob.seen))  # ... each once
    assert ga.lookups > 0  # duplicates did occur and were read back
    assert pop.champion_f[0] < 0.05


def test_selection_is_rank_based():
    # a monotone transform of the fitness leaves a rank-based GA's trajectory unchanged;
    # fitness-proportional selection would change it
    pop_a, _, _ = run(Counting())
    pop_b, _, _ = run(Counting(scale=1000.0, shift=7.0))
    np.testing.assert_array_equal(pop_a.get_x(), pop_b.get_x())


def test_no_crossover_no_mutation_keeps_only_existing_strings():
    initial = set(map(tuple, initial_population()))
    pop, _, prob = run(Counting(), gens=5, pc=0.0, pm=0.0)
    assert set(map(tuple, pop.get_x())) <= initial  # selection alone only copies strings
    assert len(set(map(tuple, pop.get_x()))) < len(initial)  # and it did select
    # the only evaluations are those of the initial population: copies are looked up
    assert sorted(prob.seen) == sorted(map(tuple, initial_population()))


def test_elitism_keeps_the_best():
    pop0, _, _ = run(Counting(), gens=1)
    best0 = pop0.champion_f[0]
    pop, _, _ = run(Counting(), gens=10, pm=0.3)
    assert pop.get_f()[:, 0].min() <= best0


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"pc": 1.5}, "ga.pc"),
        ({"pm": -0.1}, "ga.pm"),
        ({"bits": 0}, "ga.bits"),
        ({"gen": 0}, "ga.gen"),
    ],
)
def test_bad_options(kw, match):
    with pytest.raises(ValueError, match=match):
        BinaryGA(**kw)
