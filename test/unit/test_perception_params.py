"""perception_node's identity parameters: their defaults are the core's, and they reach the core."""
import dataclasses

import pytest

from followme.core.tracking.identity_params import IdentityParams
from followme.core.tracking.tracker import TrackerParams
from followme.ros.perception import identity_params as node_params

pytestmark = pytest.mark.ros   # followme.ros imports the generated messages


def defaults():
    return {p.name: p.default for p in node_params.IDENTITY_PARAMETERS}


@pytest.mark.parametrize("core, fields", [(IdentityParams, node_params.IDENTITY_FIELDS),
                                          (TrackerParams, node_params.TRACKER_FIELDS)])
def test_every_default_is_the_core_parameter_it_sets(core, fields):
    core_defaults = {f.name: f.default for f in dataclasses.fields(core)}
    for name, field in fields.items():
        assert defaults()[name] == core_defaults[field], name


def test_the_node_defaults_build_the_core_parameters_unchanged():
    p = dict(defaults(), profile_path="/tmp/target.npz")
    assert IdentityParams(**node_params.identity_params(p)) == IdentityParams()
    assert TrackerParams(**node_params.tracker_params(p)) == TrackerParams()
    with pytest.raises(ValueError, match="~confirm_evidence .* must be <= ~identity_window"):
        node_params.identity_params(dict(p, confirm_evidence=13.0))
