"""followme.core.tracking.sighting and its use: the target's last sighting survives a restart of
perception (real TargetState with the track identity, real files), and a bad file is no sighting."""
import json
import logging

import numpy as np
import pytest
from test_identity_state import TARGET_MU, D, Person, run_frame

from followme.core.target.state import TargetState
from followme.core.tracking.identity import TRACKING
from followme.core.tracking.sighting import Sighting, SightingFile, parse_sighting


def test_a_sighting_round_trips_and_is_written_at_most_once_a_period(tmp_path):
    path = tmp_path / "sub" / "target_sighting.json"
    store = SightingFile(str(path), period=1.0)
    assert store.load() is None
    store.save(Sighting((1.0, 2.0, 0.9), 10.0, 1.2))
    store.save(Sighting((5.0, 5.0, 0.9), 10.5, 1.3))             # within the period: not written
    assert store.load() == Sighting((1.0, 2.0, 0.9), 10.0, 1.2)
    store.save(Sighting((5.0, 5.0, 0.9), 11.0, 1.3))
    assert store.load().position == (5.0, 5.0, 0.9)
    store.save(Sighting((6.0, 6.0, 0.9), 3.0, 1.3))              # the clock went back: written
    assert store.load().stamp == 3.0
    store.remove()
    assert store.load() is None and not path.exists()
    store.save(Sighting((1.0, 2.0), 20.0, 0.8))   # a floor position (x, y) round-trips too
    assert store.load() == Sighting((1.0, 2.0), 20.0, 0.8)
    assert SightingFile(None).load() is None
    SightingFile(None).save(Sighting((0.0, 0.0, 0.0), 0.0, 1.0))   # nowhere: nothing happens


@pytest.mark.parametrize("text", ["", "[1, 2]",
                                  "{\"position\": [1, 2, 3, 4], \"stamp\": 1, \"ratio\": 1}",
                                  "{\"position\": [1, 2, \"x\"], \"stamp\": 1, \"ratio\": 1}",
                                  "{\"position\": [1, 2, 3], \"stamp\": NaN, \"ratio\": 1}",
                                  "{\"position\": [1, 2, 3], \"ratio\": 1}", "\x00\xff garbage"])
def test_a_malformed_sighting_is_a_value_error_and_no_sighting_on_load(tmp_path, caplog, text):
    with pytest.raises(ValueError):
        parse_sighting(text)
    path = tmp_path / "s.json"
    path.write_text(text, errors="ignore")
    with caplog.at_level(logging.WARNING):
        assert SightingFile(str(path)).load() is None
    assert "not used" in caplog.text


def test_an_unwritable_place_is_said_once_and_retried_each_period(tmp_path, caplog):
    (tmp_path / "file").write_text("x")
    store = SightingFile(str(tmp_path / "file" / "s.json"), period=1.0)      # its folder is a file
    with caplog.at_level(logging.WARNING):
        for k in range(30):
            store.save(Sighting((0.0, 0.0, 0.0), 0.1 * k, 1.0))
    assert caplog.text.count("not written") == 1


def test_a_directory_or_a_huge_file_is_no_sighting(tmp_path):
    (tmp_path / "dir.json").mkdir()
    assert SightingFile(str(tmp_path / "dir.json")).load() is None
    (tmp_path / "big.json").write_text(json.dumps({"position": [0, 0, 0], "stamp": 1, "ratio": 1,
                                                   "pad": "x" * 9000}))
    assert SightingFile(str(tmp_path / "big.json")).load() is None


def restarted_state(path, model):
    state = TargetState("synthetic", D, identity="track", sighting_path=path)
    state.set_model(model)                                       # the profile loaded at start
    return state


def calibrated_and_followed(path, rng, until=4.0):
    """A perception (track identity, sighting at ``path``) that calibrated on a person standing at
    (2.5, 0.2) for 1.5 s and tracked them until ``until`` s; (state, person)."""
    state = TargetState("synthetic", D, identity="track", sighting_path=path)
    target = Person(2.5, 0.2, TARGET_MU)
    state.start_calibration(15)
    for k in range(15):
        run_frame(state, [target], 0.1 * k, rng)
    assert state.finish_calibration().success
    for k in range(15, int(round(until * 10))):
        assert run_frame(state, [target], 0.1 * k, rng)[1].identity.state == TRACKING
    return state, target


def test_a_restarted_perception_re_acquires_the_target_where_it_was_last_seen(tmp_path):
    path = str(tmp_path / "target_sighting.json")
    rng = np.random.default_rng(11)
    state, _ = calibrated_and_followed(path, rng)   # followed for 2.5 s: the sighting is saved
    model = state.model
    saved = SightingFile(path).load()
    assert saved is not None and abs(saved.position[0] - 2.5) < 0.3 and 2.0 <= saved.stamp <= 3.9
    # perception dies at 4 s and comes back at 6 s; the target, now turned away, is at d ~1.3 lambda
    turned = Person(3.0, 0.5, TARGET_MU)
    shift = np.sqrt(max((1.3 * model.threshold) ** 2 - model.mu_d ** 2, 0.0))
    turned.mu = TARGET_MU + shift * model.sigma                  # d^2 ~ mu_d^2 + shift^2

    def states_after_restart(store_path):
        fresh, states = restarted_state(store_path, model), []
        for k in range(60, 80):
            _, update = run_frame(fresh, [turned], 0.1 * k, rng)
            states.append(update.identity.state)
        return states
    assert TRACKING in states_after_restart(path)
    # no sighting: strict evidence
    assert TRACKING not in states_after_restart(str(tmp_path / "none.json"))


def test_reset_target_forgets_the_sighting_on_disk(tmp_path):
    path = tmp_path / "target_sighting.json"
    state, _ = calibrated_and_followed(str(path), np.random.default_rng(12), until=2.5)
    assert path.exists()
    state.reset()                                                # the reset_target service
    assert not path.exists()
