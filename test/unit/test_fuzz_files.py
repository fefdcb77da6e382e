"""Fuzzing what the nodes read from disk: target profiles and scenario YAML.

Profiles: byte flips, truncations and insertions of a real saved profile, and profiles rebuilt with
random members; :meth:`TargetModel.load` gives a model whose every number is finite or a
ProfileError (issue 18 #6: NotImplementedError, TokenError and AttributeError came through).
Scenarios: every field of a shipped scenario replaced by random YAML values, and its text
corrupted byte by byte; :func:`followme.sim.scenario.load_scenario` gives a Scenario or a
ValueError (read-only use of the simulator).
"""
import copy

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from followme.core.target.model import ProfileError, TargetModel
from followme.package_data import share_path
from followme.sim.scenario import Scenario, load_scenario, parse_scenario


def fuzz(examples):
    return settings(max_examples=examples, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow,
                                           HealthCheck.function_scoped_fixture])


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    path = str(tmp_path_factory.mktemp("profiles") / "target.npz")
    TargetModel.calibrate(np.random.default_rng(0).normal(size=(12, 16)),
                          extractor="mobilenetv2_imagenet").save(path)
    with open(path, "rb") as f:
        return path, f.read()


def _load(path):
    try:
        model = TargetModel.load(path)
    except ProfileError:
        return None
    assert (np.all(np.isfinite(model.mu)) and np.all(model.sigma > 0)
            and np.isfinite(model.threshold))
    return model


@fuzz(300)
@given(data=st.data())
def test_corrupted_profile_bytes(saved, data):
    path, good = saved
    raw = bytearray(good)
    for _ in range(data.draw(st.integers(0, 6))):
        i = data.draw(st.integers(0, len(raw) - 1))
        raw[i] = data.draw(st.integers(0, 255))
    if data.draw(st.booleans()):
        raw = raw[:data.draw(st.integers(0, len(raw)))]
    if data.draw(st.booleans()):
        at = data.draw(st.integers(0, len(raw)))
        raw[at:at] = data.draw(st.binary(max_size=40))
    corrupt = path + ".corrupt.npz"
    with open(corrupt, "wb") as f:
        f.write(bytes(raw))
    _load(corrupt)


MEMBERS = ("format_version", "mu", "sigma", "threshold", "mu_d", "sigma_d", "k", "extractor_name",
           "dim", "n_calibration", "n_threshold", "created", "sigma_shrinkage", "sigma_floor")
ARRAYS = st.one_of(
    hnp.arrays(st.sampled_from([np.float32, np.float64, np.int64, np.uint8, np.bool_,
                                np.complex64]),
               hnp.array_shapes(min_dims=0, max_dims=2, min_side=0, max_side=20)),
    st.text(max_size=8).map(np.asarray), st.just(np.asarray(1)), st.just(np.asarray(np.nan)))


@fuzz(200)
@given(replaced=st.dictionaries(st.sampled_from(MEMBERS), ARRAYS, max_size=4),
       dropped=st.sets(st.sampled_from(MEMBERS), max_size=2))
def test_profiles_with_random_members(saved, replaced, dropped):
    path, _ = saved
    with np.load(path) as data:
        arrays = {key: data[key] for key in data.files}
    arrays.update(replaced)
    for key in dropped:
        arrays.pop(key, None)
    rebuilt = path + ".rebuilt.npz"
    np.savez(rebuilt, **arrays)
    model = _load(rebuilt)
    if model is not None:
        assert not dropped and model.dim == int(arrays["dim"])


def test_an_npy_file_is_a_profile_error(saved, tmp_path):
    path = str(tmp_path / "profile.npy")
    np.save(path, np.zeros(16, np.float32))
    with pytest.raises(ProfileError, match="holds one ndarray"):
        TargetModel.load(path)


SCENARIO = share_path("test", "scenarios", "follow_l.yaml")
YAML_VALUES = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-10 ** 6, 10 ** 6),
              st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=5)),
    lambda children: st.one_of(st.lists(children, max_size=4),
                               st.dictionaries(st.sampled_from(["t", "gesture", "path", "pose",
                                                                "size", "name", "target", "speed",
                                                                "color", "from", "to", "after",
                                                                "duration", "shirt", "x"]),
                                               children, max_size=4)),
    max_leaves=12)


def _paths(node, prefix=()):
    """Every (key / index) path into a YAML document."""
    items = (node.items() if isinstance(node, dict)
             else enumerate(node) if isinstance(node, list) else ())
    for key, child in items:
        yield prefix + (key,)
        yield from _paths(child, prefix + (key,))


@pytest.fixture(scope="module")
def scenario_document():
    with open(SCENARIO) as f:
        return yaml.safe_load(f)


def test_the_shipped_scenario_loads():
    assert isinstance(load_scenario(SCENARIO), Scenario)


@fuzz(120)
@given(data=st.data())
def test_scenario_fields_replaced_by_anything(scenario_document, tmp_path_factory, data):
    document = copy.deepcopy(scenario_document)
    for _ in range(data.draw(st.integers(1, 3))):
        path = data.draw(st.sampled_from(sorted(_paths(document), key=repr) or [()]))
        if not path:
            break
        node = document
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = data.draw(YAML_VALUES)
    path = str(tmp_path_factory.getbasetemp() / "scenario.yaml")
    with open(path, "w") as f:
        yaml.safe_dump(document, f)
    try:
        load_scenario(path)
    except ValueError:
        pass


@fuzz(150)
@given(data=st.data())
def test_scenario_text_corrupted(tmp_path_factory, data):
    with open(SCENARIO, "rb") as f:
        raw = bytearray(f.read())
    for _ in range(data.draw(st.integers(1, 5))):
        raw[data.draw(st.integers(0, len(raw) - 1))] = data.draw(st.integers(0, 255))
    path = str(tmp_path_factory.getbasetemp() / "scenario_text.yaml")
    with open(path, "wb") as f:
        f.write(bytes(raw))
    try:
        load_scenario(path)
    except ValueError:          # UnicodeDecodeError included
        pass


@fuzz(150)
@given(document=YAML_VALUES)
def test_scenario_documents_of_any_shape(document):
    try:
        parse_scenario(document)
    except ValueError:
        pass
