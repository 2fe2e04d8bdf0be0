"""Contact laws against published tables: the catalogue's contact family
(``railmdo.mdo.rail.validation.contact``)."""

import numpy as np
import pytest
from railmdo.vehiclemodels.contact import kalker_coefficients, kalker_table


@pytest.mark.catalogue("contact")
def test_contact_case(case, backend, check_case):
    check_case(case, backend)


def test_kalker_interpolates_linearly_between_nodes():
    g, side, c = kalker_table()
    lower, upper = (c[(side == 0) & np.isclose(g, x)][0] for x in (0.5, 0.6))
    assert kalker_coefficients(0.55, 1.0) == pytest.approx((lower + upper) / 2)
