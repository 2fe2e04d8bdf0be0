"""The method's binary-coded genetic algorithm, as a pygmo user-defined algorithm.

Goldberg's simple GA as used by He & McPhee (2005, sec. 5, MechaGen): binary strings with a
configurable number of bits per variable, a roulette wheel on the *rank* of the designs (not on
their fitness), single-point crossover with probability ``pc``, bitwise mutation with
probability ``pm``, and a look-up table so that a design string already evaluated is never
evaluated again. One elite string is kept by default (``elitism=0`` gives the plain simple GA).

Use it as ``pygmo.algorithm(BinaryGA(...))``; it runs on pygmo islands like any algorithm.
It minimizes a single objective without constraints (constraints enter by penalty).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from railmdo.mdo.discipline import is_int


class BinaryGA:
    """Binary-coded GA with rank-based roulette selection and a look-up table.

    Parameters
    ----------
    gen
        Generations per ``evolve`` call.
    bits
        Bits per variable (an int for all, or one per variable), 1..52.
    pc
        Crossover probability per pair, in [0, 1] (default 1.0).
    pm
        Mutation probability per bit, in [0, 1] (default 0.01).
    elitism
        Number of best strings copied unchanged into the next generation.
    seed
        Seed of the algorithm's own random generator.
    """

    def __init__(
        self,
        gen: int = 1,
        bits: int | Sequence[int] = 10,
        pc: float = 1.0,
        pm: float = 0.01,
        elitism: int = 1,
        seed: int = 0,
    ):
        if not (is_int(gen) and gen >= 1):
            raise ValueError(f"ga.gen: must be an integer >= 1, got {gen!r}")
        blist = [bits] if isinstance(bits, (int, np.integer)) else list(bits)
        for b in blist:
            if not (is_int(b) and 1 <= b <= 52):
                raise ValueError(f"ga.bits: each must be an integer in [1, 52], got {b!r}")
        for name, p in (("pc", pc), ("pm", pm)):
            if not (isinstance(p, (int, float)) and not isinstance(p, bool) and 0.0 <= p <= 1.0):
                raise ValueError(f"ga.{name}: must be a probability in [0, 1], got {p!r}")
        if not (is_int(elitism) and elitism >= 0):
            raise ValueError(f"ga.elitism: must be an integer >= 0, got {elitism!r}")
        self.gen = gen
        self.bits = bits if isinstance(bits, (int, np.integer)) else tuple(int(b) for b in bits)
        self.pc = float(pc)
        self.pm = float(pm)
        self.elitism = elitism
        self.seed = int(seed)
        self.rng = np.random.default_rng(seed)
        self.table: dict[bytes, float] = {}
        self.lookups = 0

    # -- coding --------------------------------------------------------------------------
    def _bits(self, n: int) -> np.ndarray:
        b = np.full(n, self.bits) if np.isscalar(self.bits) else np.asarray(self.bits)
        if len(b) != n:
            raise ValueError(f"ga.bits: {len(b)} values given for {n} variables")
        return b.astype(int)

    def encode(self, x: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> np.ndarray:
        """Nearest bit strings (rows of 0/1, most significant bit first) of designs ``x``."""
        x = np.atleast_2d(x)
        b = self._bits(x.shape[1])
        levels = (2.0**b) - 1
        k = np.rint((np.clip(x, lb, ub) - lb) / (ub - lb) * levels).astype(np.int64)
        cols = []
        for j, nb in enumerate(b):
            shifts = np.arange(nb - 1, -1, -1)
            cols.append(((k[:, j : j + 1] >> shifts) & 1).astype(np.uint8))
        return np.concatenate(cols, axis=1)

    def decode(self, s: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> np.ndarray:
        """Designs of bit strings ``s`` (rows)."""
        s = np.atleast_2d(s)
        b = self._bits(len(lb))
        out = np.empty((s.shape[0], len(b)))
        pos = 0
        for j, nb in enumerate(b):
            weights = 2 ** np.arange(nb - 1, -1, -1, dtype=np.int64)
            k = s[:, pos : pos + nb].astype(np.int64) @ weights
            out[:, j] = lb[j] + (ub[j] - lb[j]) * k / (2.0**nb - 1)
            pos += nb
        return out

    def snap(self, x: np.ndarray, lb, ub) -> np.ndarray:
        """Round designs to the GA's grid (used to seed an initial population)."""
        lb, ub = np.asarray(lb, float), np.asarray(ub, float)
        return self.decode(self.encode(np.asarray(x, float), lb, ub), lb, ub)

    # -- pygmo interface ------------------------------------------------------------------
    def evolve(self, pop):
        prob = pop.problem
        if prob.get_nobj() != 1 or prob.get_nc() != 0:
            raise ValueError("BinaryGA: single-objective, unconstrained problems only")
        n = len(pop)
        if n < 2:
            raise ValueError("BinaryGA: needs a population of at least 2")
        if self.elitism >= n:
            raise ValueError(f"ga.elitism ({self.elitism}) must be < population size ({n})")
        lb, ub = (np.asarray(v, float) for v in prob.get_bounds())
        strings = self.encode(pop.get_x(), lb, ub)
        fit = pop.get_f()[:, 0].copy()
        for s, f in zip(strings, fit, strict=True):
            self.table.setdefault(np.packbits(s).tobytes() + bytes([len(s) % 8]), float(f))
        nbits = strings.shape[1]
        # rank-based roulette: the best gets weight n, the worst 1
        weights = np.arange(n, 0, -1, dtype=float)
        probs = weights / weights.sum()
        for _ in range(self.gen):
            order = np.argsort(fit, kind="stable")
            parents = order[self.rng.choice(n, size=n, p=probs)]
            children = strings[parents].copy()
            for a in range(0, n - 1, 2):
                if nbits > 1 and self.rng.random() < self.pc:
                    site = int(self.rng.integers(1, nbits))
                    tail = children[a, site:].copy()
                    children[a, site:] = children[a + 1, site:]
                    children[a + 1, site:] = tail
            flips = self.rng.random(children.shape) < self.pm
            children ^= flips.astype(np.uint8)
            if self.elitism:
                children[: self.elitism] = strings[order[: self.elitism]]
            xs = self.decode(children, lb, ub)
            newfit = np.empty(n)
            for i in range(n):
                key = np.packbits(children[i]).tobytes() + bytes([nbits % 8])
                f = self.table.get(key)
                if f is None:
                    f = float(prob.fitness(xs[i])[0])
                    self.table[key] = f
                else:
                    self.lookups += 1
                newfit[i] = f
            strings, fit = children, newfit
        xs = self.decode(strings, lb, ub)
        for i in range(n):
            pop.set_xf(i, xs[i], [fit[i]])
        return pop

    def get_name(self) -> str:
        return "BinaryGA (rank roulette, look-up table; He & McPhee 2005)"

    def get_extra_info(self) -> str:
        return (
            f"bits={self.bits} pc={self.pc} pm={self.pm} elitism={self.elitism} "
            f"table={len(self.table)} lookups={self.lookups}"
        )
