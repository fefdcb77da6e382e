"""docs/PARAMETERS.md is what followme.tools.param_docs makes of the nodes' PARAMETERS tables."""
import os

import pytest

from followme.tools.param_docs import render

pytestmark = pytest.mark.ros   # imports ROS packages

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_parameters_page_is_current():
    with open(os.path.join(REPO, "docs", "PARAMETERS.md")) as f:
        shipped = f.read()
    assert shipped == render(), (
        "docs/PARAMETERS.md is stale: python -m followme.tools.param_docs > docs/PARAMETERS.md")
