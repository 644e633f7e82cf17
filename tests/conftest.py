import numpy as np
import pytest

import forceimpedance as fi

# The paper's translational gains (section 4) and environment.
MD, BD, KD, KE = 200.0, 1.2e4, 1.8e5, 2e6


@pytest.fixture
def paper_axis():
    return fi.Impedance(MD, BD, KD)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
