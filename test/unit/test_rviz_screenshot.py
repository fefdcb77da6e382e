"""followme.tools.rviz_screenshot, the demo's rviz screenshot: the moment, the blank check, Xvfb."""
import shutil

import numpy as np
import pytest

from followme.tools import rviz_screenshot


def test_the_moment_is_following_past_half_or_late():
    line = ("[INFO] [1.0, 25.0]: scenario_monitor: [follow_l] t  25.0 / 45 s  Follow robot-target "
            "2.20 m  collisions 0")
    assert rviz_screenshot.wanted(line)
    assert not rviz_screenshot.wanted(line.replace("Follow", "Steady"))
    assert not rviz_screenshot.wanted(line.replace("t  25.0", "t  20.0"))
    assert rviz_screenshot.wanted(line.replace("t  25.0", "t  40.0").replace("Follow", "Search"))
    assert not rviz_screenshot.wanted("scenario_director: t 25.00 s: follow")
    crossing = ("scenario_monitor: [distractors] t  25.0 / 50 s  Follow robot-target 2.2 m  "
                "collisions 0")
    assert not rviz_screenshot.wanted(crossing)   # its moment: the crosser, at 30 s
    assert rviz_screenshot.wanted(crossing.replace("t  25.0", "t  30.0"))


def test_content_fraction():
    image = np.zeros((100, 200, 3), np.uint8)
    assert rviz_screenshot.content_fraction(image) == 0.0
    image[:10, :, 1] = 255
    assert rviz_screenshot.content_fraction(image) == pytest.approx(0.1)


def test_unavailable_names_what_is_missing(monkeypatch):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    assert "Xvfb and rviz not installed" in rviz_screenshot.unavailable()
    monkeypatch.setattr(shutil, "which", lambda name: "/usr/bin/" + name)
    assert rviz_screenshot.unavailable() == ""


@pytest.mark.skipif(shutil.which("Xvfb") is None,
                    reason="Xvfb not installed (make setup installs it)")
def test_a_private_display_starts_grabs_blank_and_stops(tmp_path):
    pytest.importorskip("PIL.ImageGrab")
    display = rviz_screenshot.VirtualDisplay(size=(320, 200))
    try:
        assert display.name.startswith(":")
        path = tmp_path / "shot.png"
        assert rviz_screenshot.grab(display.name, str(path)) == 0.0     # nothing drawn: blank
        assert path.stat().st_size > 0
    finally:
        display.close()
    assert display.process.poll() is not None
