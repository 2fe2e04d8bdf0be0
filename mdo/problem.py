"""The bridge between pygmo and the study: a UDP whose fitness reads a look-up table.

pygmo algorithms call ``fitness`` one design at a time from inside ``evolve``. To evaluate a
generation as one parallel batch, :func:`evolve_with_prefetch` first runs ``evolve`` on a copy
of the algorithm and population (their random state included) with a table that records every
design it does not know yet, evaluates those designs as one batch, and repeats until a pass
finds every design in the table; that pass is the real generation. In one generation the
designs of pygmo's generational algorithms (sga, de, cmaes, nsga2, moead_gen, the binary GA)
do not depend on each other's fitness, so this takes two passes.
"""

from __future__ import annotations

import copy
import hashlib
from collections.abc import Callable, Sequence

import numpy as np

_TABLES: dict[str, FitnessTable] = {}


class FitnessTable:
    """Fitness vectors by design hash; records the designs asked for but unknown."""

    def __init__(self, key: str, names: Sequence[str], nobj: int):
        self.key = key
        self.names = tuple(names)
        self.nobj = nobj
        self._prefix = hashlib.sha256("\x1f".join(self.names).encode())
        self.values: dict[str, list[float]] = {}
        self.misses: dict[str, np.ndarray] = {}

    def hash(self, x: np.ndarray) -> str:
        """Same value as :func:`railmdo.mdo.store.design_hash` of the named design."""
        h = self._prefix.copy()
        h.update(np.ascontiguousarray(x, dtype="<f8").tobytes())
        return h.hexdigest()[:32]

    def lookup(self, x: np.ndarray) -> list[float]:
        h = self.hash(x)
        f = self.values.get(h)
        if f is not None:
            return f
        self.misses.setdefault(h, np.array(x, dtype=float))
        return [0.0] * self.nobj


def register(table: FitnessTable) -> FitnessTable:
    """Make a table reachable by its key from :class:`StudyProblem` (in this process)."""
    _TABLES[table.key] = table
    return table


def unregister(key: str) -> None:
    _TABLES.pop(key, None)


class StudyProblem:
    """pygmo UDP: box bounds, ``nobj`` objectives, fitness from a registered table.

    It carries only the table's key, so copies of populations stay small and pickle.
    """

    def __init__(self, key: str, lower: Sequence[float], upper: Sequence[float], nobj: int = 1):
        self.key = key
        self.lower = list(map(float, lower))
        self.upper = list(map(float, upper))
        self.nobj = int(nobj)

    def fitness(self, x):
        return _TABLES[self.key].lookup(x)

    def get_bounds(self):
        return (self.lower, self.upper)

    def get_nobj(self):
        return self.nobj

    def get_name(self):
        return f"railmdo study problem ({self.key})"


def evolve_with_prefetch(
    pairs: Sequence[tuple],
    table: FitnessTable,
    fill: Callable[[list[np.ndarray]], None],
    max_passes: int = 100,
) -> list[tuple]:
    """Evolve every (algorithm, population) pair once, evaluating their designs in batches.

    Parameters
    ----------
    pairs
        ``(pygmo.algorithm, pygmo.population)`` per island; not modified.
    table
        The registered fitness table the populations' problem reads.
    fill
        Called with the unknown designs of a pass (all islands together); must put their
        fitness into ``table.values``.

    Returns
    -------
    list of (algorithm, population) after one ``evolve`` each.
    """
    result: list[tuple | None] = [None] * len(pairs)
    pending = list(range(len(pairs)))
    for _ in range(max_passes):
        unknown: dict[str, np.ndarray] = {}
        still: list[int] = []
        for i in pending:
            algo, pop = copy.deepcopy(pairs[i][0]), copy.deepcopy(pairs[i][1])
            table.misses = {}
            pop = algo.evolve(pop)
            if table.misses:
                unknown.update(table.misses)
                still.append(i)
            else:
                result[i] = (algo, pop)
        table.misses = {}
        if not still:
            return result  # type: ignore[return-value]
        fill(list(unknown.values()))
        pending = still
    raise RuntimeError(f"evolve_with_prefetch: designs still unknown after {max_passes} passes")
