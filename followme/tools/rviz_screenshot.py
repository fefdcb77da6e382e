"""The demo's rviz screenshots: a private Xvfb display, when to grab it, the grab and a blank check.

`make demo` runs each scenario with ``rviz:=true`` on a virtual X display of its own (Xvfb, from
Debian's ``xvfb`` package, installed by ``make setup`` with ``rviz``) and grabs the screen once, at
a chosen moment of the scenario (:func:`wanted`: the first monitor progress line past
:data:`SHOT_FRACTION` of the scenario while following, else the first past
:data:`LATE_FRACTION`; :data:`SHOT_TIMES` for scenarios whose point is elsewhere). The grab is
Pillow's ``ImageGrab.grab(xdisplay=...)`` (its X11 support comes with the pip wheel). Without Xvfb
or rviz the demo runs as before and says the screenshot was skipped; it never fails because of a
display.
"""
import os
import re
import shutil
import subprocess
from typing import Optional

import numpy as np

SCREEN = (1600, 1000)
SHOT_FRACTION = 0.5     # of the scenario's duration: the earliest moment for the screenshot
LATE_FRACTION = 0.8     # ... taken then whatever the state
MIN_CONTENT = 0.05      # least fraction of the 3D view's pixels that are not its background
PROGRESS = re.compile(r"scenario_monitor: \[([^\]]+)\] t\s+([\d.]+) / ([\d.]+) s\s+(\S+)")
#: scenario -> simulated s of its screenshot, where the default moment misses what it is about
SHOT_TIMES = {"distractors": 30.0}   # the crosser passes near the target, the lookalike in view


def unavailable() -> str:
    """Why no screenshot can be taken here ("" when Xvfb and rviz are installed)."""
    missing = [name for name in ("Xvfb", "rviz") if shutil.which(name) is None]
    return (f"{' and '.join(missing)} not installed (make setup installs them on Debian 12)"
            if missing else "")


def wanted(line: str) -> bool:
    """Whether a monitor progress line is the moment for the screenshot."""
    match = PROGRESS.search(line)
    if not match:
        return False
    name, t, duration, state = (match.group(1), float(match.group(2)), float(match.group(3)),
                                match.group(4))
    if name in SHOT_TIMES:
        return t >= SHOT_TIMES[name]
    return t >= LATE_FRACTION * duration or (t >= SHOT_FRACTION * duration and state == "Follow")


class VirtualDisplay:
    """An Xvfb server on a free display number (``-displayfd``), stopped by :meth:`close`."""

    def __init__(self, size=SCREEN, timeout=20.0):
        read, write = os.pipe()
        self.process = subprocess.Popen(
            ["Xvfb", "-displayfd", str(write), "-screen", "0", f"{size[0]}x{size[1]}x24",
             "-nolisten", "tcp"],
            pass_fds=(write,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(write)
        number = b""
        try:
            import select
            while not number.endswith(b"\n"):
                ready, _, _ = select.select([read], [], [], timeout)
                chunk = os.read(read, 16) if ready else b""
                if not chunk:
                    raise OSError("Xvfb did not start (no display number within "
                                  f"{timeout:.0f} s, exit status {self.process.poll()})")
                number += chunk
        except OSError:
            self.close()
            raise
        finally:
            os.close(read)
        self.name = ":" + number.decode().strip()

    def close(self):
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()


def content_fraction(image: np.ndarray) -> float:
    """Fraction of pixels of an HxWx3 image that differ from its most common colour (0: blank)."""
    pixels = image.reshape(-1, image.shape[-1]).astype(np.int32)
    codes = (pixels[:, 0] << 16) | (pixels[:, 1] << 8) | pixels[:, 2]
    values, counts = np.unique(codes, return_counts=True)
    return 1.0 - counts.max() / float(len(codes))


def grab(display: str, path: str) -> Optional[float]:
    """Save the screen of ``display`` to ``path``: the 3D view's content fraction, None on failure.

    The 3D view is the right part of the window (config/followme.rviz keeps its panels on the left).
    """
    from PIL import ImageGrab
    try:
        image = ImageGrab.grab(xdisplay=display)
    except OSError:
        return None
    image.save(path)
    pixels = np.asarray(image.convert("RGB"))
    return content_fraction(pixels[60:-40, pixels.shape[1] // 3:])
