"""Whether PyBullet's GUI can open here: a check without pybullet, made before anything is built."""

from __future__ import annotations

import os
import sys

__all__ = ["require_display"]


def require_display() -> None:
    """Check that PyBullet's GUI can open here, without opening it.

    On X11 systems, without a display PyBullet's GUI ``connect`` ends the whole process.

    Raises
    ------
    RuntimeError
        In one line, when no display is set (``DISPLAY`` empty on an X11 system).
    """
    if sys.platform not in ("darwin", "win32") and not os.environ.get("DISPLAY"):
        raise RuntimeError(
            "render_mode='human' opens PyBullet's GUI, which needs a display, and DISPLAY is not set "
            "(headless: use render_mode='rgb_array')"
        )
