"""A study of the MDO core's toy problem (``railmdo.mdo.testing``), shared by the study,
timeout and interrupt tests."""

from railmdo.mdo.algorithms import Optimizer
from railmdo.mdo.formulations import Hybrid
from railmdo.mdo.scalarization import WeightedSum
from railmdo.mdo.study import Study
from railmdo.mdo.testing import toy_disciplines, toy_variables


def toy_study(optimizer: Optimizer, disciplines=None, **kwargs) -> Study:
    """The toy disciplines (or ``disciplines``, e.g. wrapped to fail) and variables, the
    hybrid formulation and the utility f1 + f2, run by ``optimizer``; ``kwargs`` go to
    :class:`Study` (``progress`` is None unless given)."""
    return Study(
        toy_disciplines() if disciplines is None else disciplines,
        toy_variables(),
        Hybrid(),
        WeightedSum({"f1": 1.0, "f2": 1.0}),
        optimizer,
        **{"progress": None, **kwargs},
    )
