"""followme.core.target.identity_rules: the factory's rule per name, a rule object injected into a
real TargetState deciding as its name does, a rule with the factory's arguments refused, and each
rule's diagnostics lines (real model, real tracker, real adapter)."""
import numpy as np
import pytest
from test_identity_state import OTHER_MU, TARGET_MU, D, Person, run_frame

from followme.core.target.identity_rules import (
    Adaptation,
    AdaptiveRule,
    PaperRule,
    TrackRule,
    make_identity,
)
from followme.core.target.model import TargetModel
from followme.core.target.state import TargetState
from followme.core.target.tracked import TrackedIdentity


def model():
    rng = np.random.default_rng(1)
    features = TARGET_MU + rng.normal(scale=0.3, size=(40, D))
    return TargetModel.calibrate(features, extractor="synthetic")


def test_the_factory_builds_one_rule_per_name_and_refuses_bad_ones():
    assert type(make_identity("paper")) is PaperRule
    assert type(make_identity("paper", adapt=True)) is AdaptiveRule
    track = make_identity("track", adapt=True, tracker_params={"max_age": 0.3})
    assert type(track) is TrackRule and track.adaptation is not None
    assert track.tracked.tracker.params.max_age == 0.3
    with pytest.raises(ValueError, match="identity must be 'paper' or 'track'"):
        make_identity("tracks")
    with pytest.raises(ValueError, match="adapt_params: .*dampng"):
        make_identity("paper", adapt_params={"dampng": 0.1})      # checked while adapt is off too
    with pytest.raises(ValueError, match="tracker / identity parameters"):
        make_identity("track", identity_params={"windw": 3})


def test_an_injected_rule_decides_as_the_rule_of_its_name():
    by_name = TargetState("synthetic", D, identity="track")
    injected = TargetState("synthetic", D, identity=TrackRule(TrackedIdentity()))
    for state in (by_name, injected):
        state.set_model(model())
    updates = {}
    for name, state in (("name", by_name), ("rule", injected)):
        rng = np.random.default_rng(4)
        people = [Person(3.0, 0.5, TARGET_MU), Person(4.0, -1.5, OTHER_MU)]
        updates[name] = [run_frame(state, people, 0.1 * k, rng)[1] for k in range(15)]
    assert [u.identity for u in updates["name"]] == [u.identity for u in updates["rule"]]
    last = updates["rule"][-1]
    assert last.identity.state == "tracking" and last.target_index == 0
    assert injected.tracked is injected.identity.tracked and not injected.adapt


def test_a_rule_object_with_the_factory_s_arguments_is_refused():
    for kwargs in ({"adapt": True}, {"sighting_path": "/tmp/x.json"}, {"tracker_params": {}}):
        with pytest.raises(ValueError, match="only with identity given by name"):
            TargetState("synthetic", D, identity=PaperRule(), **kwargs)
    with pytest.raises(ValueError, match="identity must be an IdentityRule or a name"):
        TargetState("synthetic", D, identity=3)


def test_each_rule_says_its_state_in_its_diagnostics_lines():
    paper, adaptive = PaperRule(), AdaptiveRule(Adaptation({"damping": 0.1}))
    assert paper.diagnostics() == [("adaptation", "off")]
    assert adaptive.diagnostics() == [("adaptation", "on: no model yet")]
    adaptive.use(model())
    assert adaptive.diagnostics() == [("adaptation", "on: 0 updates, 0 refused")]
    state = TargetState("synthetic", D, identity="track", tracker_params={"max_age": 0.3})
    state.set_model(model())
    lines = dict(state.identity.diagnostics())
    assert lines == {"identity": "no frame judged yet", "re-acquisition": "closed",
                     "adaptation": "off"}
    rng = np.random.default_rng(3)
    for k in range(20):
        run_frame(state, [Person(3.0, 0.5, TARGET_MU)], 0.1 * k, rng)
    assert dict(state.identity.diagnostics())["identity"].startswith("tracking, track ")
    for k in range(20, 30):                                   # it leaves the view: its track ends
        run_frame(state, [], 0.1 * k, rng)
    lines = dict(state.identity.diagnostics())
    assert lines["identity"] == "searching"
    assert lines["re-acquisition"].startswith("open near (3.00, 0.50)")
