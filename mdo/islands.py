"""Islands and migration: a synchronous, reproducible archipelago.

Each island is a (pygmo algorithm, pygmo population) pair. Every generation all islands evolve
once (their designs evaluated together as one batch), and every ``interval`` generations the
best ``migrants`` of each island move along the topology's edges, replacing the worst of the
receiving island when better. Unlike ``pygmo.archipelago`` (asynchronous threads), the order of
events is fixed, so a study with a seed is reproducible and can be checkpointed and resumed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pygmo as pg
from railmdo.mdo.discipline import is_int

TOPOLOGIES = ("ring", "fully_connected", "unconnected")


@dataclass(frozen=True)
class Migration:
    """Migration settings.

    Parameters
    ----------
    topology
        "ring", "fully_connected" or "unconnected".
    interval
        Generations between migrations (>= 1).
    migrants
        Individuals sent by each island along each edge (>= 0).
    """

    topology: str = "ring"
    interval: int = 5
    migrants: int = 1

    def __post_init__(self):
        if self.topology not in TOPOLOGIES:
            raise ValueError(
                f"migration.topology: must be one of {TOPOLOGIES}, got {self.topology!r}"
            )
        if not (is_int(self.interval) and self.interval >= 1):
            raise ValueError(f"migration.interval: must be an integer >= 1, got {self.interval!r}")
        if not (is_int(self.migrants) and self.migrants >= 0):
            raise ValueError(f"migration.migrants: must be an integer >= 0, got {self.migrants!r}")


def make_topology(name: str, n: int) -> pg.topology:
    """A pygmo topology with ``n`` vertices."""
    if name == "ring":
        return pg.topology(pg.ring(n, 1.0))
    if name == "fully_connected":
        return pg.topology(pg.fully_connected(n, 1.0))
    if name == "unconnected":
        return pg.topology(pg.unconnected())
    raise ValueError(f"topology: must be one of {TOPOLOGIES}, got {name!r}")


def _best(f: np.ndarray, k: int) -> list[int]:
    if f.shape[1] == 1:
        return list(np.argsort(f[:, 0], kind="stable")[:k])
    return list(pg.select_best_N_mo(f.tolist(), k))


def _worst(f: np.ndarray) -> int:
    if f.shape[1] == 1:
        return int(np.argsort(f[:, 0], kind="stable")[-1])
    return int(pg.sort_population_mo(f.tolist())[-1])


def _better(a: np.ndarray, b: np.ndarray) -> bool:
    if len(a) == 1:
        return bool(a[0] < b[0])
    return bool(pg.pareto_dominance(a, b))


def migrate(populations: Sequence[pg.population], topology: pg.topology, migrants: int) -> int:
    """Move migrants along the topology in place; returns how many individuals moved."""
    if migrants <= 0 or len(populations) < 2:
        return 0
    outgoing = []
    for pop in populations:
        x, f = pop.get_x(), pop.get_f()
        idx = _best(f, min(migrants, len(pop)))
        outgoing.append([(x[i].copy(), f[i].copy()) for i in idx])
    moved = 0
    for i, pop in enumerate(populations):
        sources = [int(s) for s in topology.get_connections(i)[0]]
        for s in sources:
            for x, f in outgoing[s]:
                px = pop.get_x()
                if any(np.array_equal(x, row) for row in px):
                    continue
                w = _worst(pop.get_f())
                if _better(f, pop.get_f()[w]):
                    pop.set_xf(w, x, f)
                    moved += 1
    return moved
