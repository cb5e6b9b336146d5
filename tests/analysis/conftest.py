"""The design every analysis test shares: the built dist/, its schedule and the controller's gains."""

from __future__ import annotations

import pytest

from support.units import SCHEDULE_JSON, built


@pytest.fixture(scope="session")
def analysis_design():
    from riderless.analysis.design import Design

    return Design.from_dist(built(SCHEDULE_JSON).parent, refine=2)
