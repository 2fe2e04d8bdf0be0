"""Straight-line Python code from a function written against an ``ops`` namespace.

The curving model's force functions are written once against an ``ops`` namespace (plain
floats, numpy arrays, Exudyn's symbolic reals). :func:`compile_function` runs such a function
once on :class:`Traced` placeholders and writes what it computed as one flat Python function
of floats: constants folded, every repeated subexpression computed once, nothing that does not
reach an output. A Python right-hand side then costs a few dozen nanoseconds per operation
instead of the calls, dictionaries and short vectors of the generic code (the reference
curving route's right-hand side: about 7 times faster, the same floating-point operations).

Only what the ``ops`` namespace and the arithmetic operators do is recorded: a Python ``if``
on a traced value raises (``bool()`` of a placeholder), so that a branch cannot be baked in
silently.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

#: The functions the generated code calls, by name.
_FUNCTIONS = {
    "min": min,
    "max": max,
    "sqrt": math.sqrt,
    "cos": math.cos,
    "sin": math.sin,
    "abs": abs,
}
_BINARY = {"add": "+", "sub": "-", "mul": "*", "div": "/", "pow": "**"}


def _step(x: float) -> float:
    return 1.0 if x > 0 else 0.0


def _sign(x: float) -> float:
    return float((x > 0) - (x < 0))


_FUNCTIONS.update(step=_step, sign=_sign)
#: Written inline (a conditional expression costs less than a call): the same results as
#: ``min``, ``max`` (which return the first argument unless the second is smaller / larger).
_INLINE = {
    "min": "{1} if {1} < {0} else {0}",
    "max": "{1} if {1} > {0} else {0}",
    "step": "1.0 if {0} > 0 else 0.0",
}


class _Tape:
    """The recorded operations (hash-consed: an operation on the same arguments is one
    node)."""

    def __init__(self) -> None:
        self.nodes: list[tuple[str, tuple]] = []
        self.index: dict[tuple, Traced] = {}

    def node(self, op: str, args: tuple) -> Traced | float:
        if not any(isinstance(a, Traced) for a in args):  # constants: fold
            return _evaluate(op, args)
        simple = _simplify(op, args)
        if simple is not None:
            return simple
        key = (op, tuple(a.id if isinstance(a, Traced) else ("c", a) for a in args))
        found = self.index.get(key)
        if found is None:
            found = Traced(self, len(self.nodes))
            self.nodes.append((op, args))
            self.index[key] = found
        return found


def _evaluate(op: str, args: tuple) -> float:
    if op in _BINARY:
        a, b = args
        return {
            "add": a + b,
            "sub": a - b,
            "mul": a * b,
            "div": a / b,
            "pow": a**b,
        }[op]
    if op == "neg":
        return -args[0]
    return float(_FUNCTIONS[op](*args))


def _simplify(op: str, args: tuple):
    """x + 0, x - 0, x * 1, x / 1 -> x; x * 0 -> 0 (the model's coefficient matrices are
    sparse: a traced matrix product is mostly such terms)."""
    if op in ("add", "sub", "mul", "div") and len(args) == 2:
        a, b = args
        if op == "add" and not isinstance(a, Traced) and a == 0.0:
            return b
        if op in ("add", "sub") and not isinstance(b, Traced) and b == 0.0:
            return a
        if op in ("mul", "div") and not isinstance(b, Traced) and b == 1.0:
            return a
        if op == "mul" and not isinstance(a, Traced) and a == 1.0:
            return b
        if op == "mul" and any(not isinstance(x, Traced) and x == 0.0 for x in (a, b)):
            return 0.0
    return None


class Traced:
    """A placeholder float whose operations are recorded on a tape."""

    __slots__ = ("tape", "id")

    def __init__(self, tape: _Tape, id: int) -> None:
        self.tape, self.id = tape, id

    def _op(self, op, *args):
        if any(isinstance(a, (tuple, list, np.ndarray)) for a in args):
            return NotImplemented  # a vector's or an array's own operator
        return self.tape.node(op, args)

    def __add__(self, o):
        return self._op("add", self, _float(o))

    def __radd__(self, o):
        return self._op("add", _float(o), self)

    def __sub__(self, o):
        return self._op("sub", self, _float(o))

    def __rsub__(self, o):
        return self._op("sub", _float(o), self)

    def __mul__(self, o):
        return self._op("mul", self, _float(o))

    def __rmul__(self, o):
        return self._op("mul", _float(o), self)

    def __truediv__(self, o):
        return self._op("div", self, _float(o))

    def __rtruediv__(self, o):
        return self._op("div", _float(o), self)

    def __pow__(self, o):
        return self._op("pow", self, _float(o))

    def __neg__(self):
        return self._op("neg", self)

    def __bool__(self):
        raise TypeError("a Python branch on a traced value: use the ops namespace")

    def _compare(self, other):
        raise TypeError("a comparison of a traced value: use the ops namespace (step)")

    __gt__ = __lt__ = __ge__ = __le__ = _compare


def _float(x):
    if isinstance(x, (Traced, tuple, list, np.ndarray)):
        return x
    return float(x)


def _call(name: str) -> Callable:
    def f(*args):
        args = tuple(_float(a) for a in args)
        tape = next((a.tape for a in args if isinstance(a, Traced)), None)
        return _evaluate(name, args) if tape is None else tape.node(name, args)

    return f


class TraceOps:
    """The ``ops`` namespace on :class:`Traced` values (vectors as tuples of them)."""

    minimum = staticmethod(_call("min"))
    maximum = staticmethod(_call("max"))
    sqrt = staticmethod(_call("sqrt"))
    cos = staticmethod(_call("cos"))
    sin = staticmethod(_call("sin"))
    abs = staticmethod(_call("abs"))
    sign = staticmethod(_call("sign"))
    step = staticmethod(_call("step"))

    @staticmethod
    def pow(x, p):
        return x**p if isinstance(x, Traced) else float(x) ** p

    @staticmethod
    def vector(entries):
        return Vector(entries)

    @staticmethod
    def norm(v):
        return TraceOps.sqrt(sum((a * a for a in v), 0.0))

    @staticmethod
    def mult(v, w):
        return Vector([a * b for a, b in zip(v, w, strict=True)])

    @staticmethod
    def scale(s, v):
        return Vector([s * a for a in v])


class Vector(tuple):
    """A short vector of traced values or floats: sums and products by a scalar."""

    __slots__ = ()

    def __add__(self, other):
        return Vector([a + b for a, b in zip(self, other, strict=True)])

    __radd__ = __add__

    def __mul__(self, s):
        return Vector([s * a for a in self])

    __rmul__ = __mul__


def compile_function(
    fn: Callable[..., Sequence], sizes: Sequence[int], name: str = "compiled"
) -> tuple[Callable[..., list[float]], str]:
    """Trace ``fn(*inputs)`` with placeholder sequences of the given ``sizes`` (a size 0 is
    a scalar) and return ``(function, source)``: the function takes the same arguments as
    floats (sequences for the vector inputs) and returns the outputs as a list of floats."""
    tape = _Tape()
    inputs, names = [], []
    for k, n in enumerate(sizes):
        if n == 0:
            inputs.append(_input(tape, f"a{k}"))
            names.append([f"a{k}"])
        else:
            inputs.append([_input(tape, f"a{k}_{i}") for i in range(n)])
            names.append([f"a{k}_{i}" for i in range(n)])
    outputs = list(fn(*inputs))
    # what reaches an output, in tape order
    needed = set()
    stack = [o.id for o in outputs if isinstance(o, Traced)]
    while stack:
        i = stack.pop()
        if i in needed:
            continue
        needed.add(i)
        stack.extend(a.id for a in tape.nodes[i][1] if isinstance(a, Traced))
    lines = [f"def {name}({', '.join(f'a{k}' for k in range(len(sizes)))}):"]
    for k, n in enumerate(sizes):
        if n:
            lines.append(f"    {', '.join(names[k])}, = a{k}")

    def ref(a) -> str:
        return _VARS[a.id] if isinstance(a, Traced) else repr(float(a))

    _VARS: dict[int, str] = {}
    for i, (op, args) in enumerate(tape.nodes):
        if op == "input":
            _VARS[i] = args[0]
            continue
        if i not in needed:
            continue
        _VARS[i] = f"v{i}"
        if op in _BINARY:
            expr = f"{ref(args[0])} {_BINARY[op]} {ref(args[1])}"
        elif op == "neg":
            expr = f"-{ref(args[0])}"
        elif op in _INLINE:
            expr = _INLINE[op].format(*(ref(a) for a in args))
        else:
            expr = f"{op}({', '.join(ref(a) for a in args)})"
        lines.append(f"    v{i} = {expr}")
    lines.append(f"    return [{', '.join(ref(o) for o in outputs)}]")
    source = "\n".join(lines) + "\n"
    scope = dict(_FUNCTIONS, inf=math.inf, nan=math.nan)
    exec(compile(source, f"<{name}>", "exec"), scope)  # noqa: S102 - our own generated code
    return scope[name], source


def _input(tape: _Tape, name: str) -> Traced:
    node = Traced(tape, len(tape.nodes))
    tape.nodes.append(("input", (name,)))
    return node
