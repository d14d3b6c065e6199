"""The window of ``render_mode="human"``: shows the ``rgb_array`` pictures in a pygame window.

One job: :class:`Window` opens a window the size of the first frame it is given and shows each
frame at the environment's ``render_fps``. Nothing here draws; the pictures come from
:mod:`helplab.pictures`.

pygame is optional (``pip install pygame``). :func:`human_rendering_problem` says, without
importing it, what would stop a window (no pygame, or no display); :func:`check_human_rendering`
makes sure (it imports pygame and starts its display) and raises an error that names what is
missing. Without a display SDL falls back to its ``offscreen`` or ``dummy`` driver, which shows
nothing; that counts as no display unless ``SDL_VIDEODRIVER`` asks for that driver by name (how
a headless test or a video recorder opts in).
"""

from __future__ import annotations

import importlib.util
import os
import sys

import numpy as np
from gymnasium.error import DependencyNotInstalled

__all__ = ["Window", "NoDisplayError", "human_rendering_problem", "check_human_rendering"]

_HEADLESS_DRIVERS = {"offscreen", "dummy"}


class NoDisplayError(RuntimeError):
    """``render_mode="human"`` was asked for where no window can be shown."""


def _pygame_missing() -> str:
    return (
        'render_mode="human" needs pygame, which is not installed: `pip install pygame`, '
        'or use render_mode="rgb_array" and show the frames yourself'
    )


def _no_display(detail: str) -> str:
    return (
        f'render_mode="human" needs a display, and none is available ({detail}): run it where a '
        'display is (DISPLAY or WAYLAND_DISPLAY set), or use render_mode="rgb_array"; to open a '
        "window anyway on a headless machine, set SDL_VIDEODRIVER=dummy"
    )


def human_rendering_problem() -> str | None:
    """Why no window could be shown here, or ``None`` if one probably can (a quick look that
    imports nothing: pygame can be found, and a display is named or the platform has one)."""
    if importlib.util.find_spec("pygame") is None:
        return _pygame_missing()
    if os.environ.get("SDL_VIDEODRIVER"):
        return None
    if sys.platform.startswith(("win", "darwin")):
        return None
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return None
    return _no_display("neither DISPLAY nor WAYLAND_DISPLAY is set")


def _import_pygame():
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame
    except ImportError as error:
        raise DependencyNotInstalled(_pygame_missing()) from error
    return pygame


def check_human_rendering() -> None:
    """Raises unless a window can be shown: :class:`gymnasium.error.DependencyNotInstalled`
    without pygame, :class:`NoDisplayError` without a display."""
    pygame = _import_pygame()
    try:
        pygame.display.init()
    except pygame.error as error:
        raise NoDisplayError(_no_display(f"pygame: {error}")) from error
    driver = pygame.display.get_driver()
    asked = os.environ.get("SDL_VIDEODRIVER", "").split(",")
    if driver in _HEADLESS_DRIVERS and driver not in asked:
        pygame.display.quit()
        raise NoDisplayError(_no_display(f"SDL found only its {driver!r} video driver, which shows nothing"))


class Window:
    """A pygame window showing ``rgb_array`` frames at ``fps`` frames a second."""

    def __init__(self, title: str, fps: float):
        check_human_rendering()
        self._pygame = _import_pygame()
        self.title = title
        self.fps = fps
        self._surface = None
        self._clock = None

    def show(self, frame: np.ndarray) -> None:
        """Shows one ``(height, width, 3)`` uint8 frame, then waits for the next frame's time."""
        pygame = self._pygame
        height, width = frame.shape[:2]
        if self._surface is None or self._surface.get_size() != (width, height):
            pygame.display.init()
            pygame.display.set_caption(self.title)
            self._surface = pygame.display.set_mode((width, height))
            self._clock = pygame.time.Clock()
        pygame.surfarray.blit_array(self._surface, np.ascontiguousarray(frame.transpose(1, 0, 2)))
        pygame.event.pump()
        pygame.display.flip()
        self._clock.tick(self.fps)

    def shown(self) -> np.ndarray | None:
        """What the window shows now, as a ``(height, width, 3)`` uint8 array (``None`` before
        the first frame)."""
        if self._surface is None:
            return None
        return np.transpose(self._pygame.surfarray.array3d(self._surface), (1, 0, 2)).astype(np.uint8)

    def close(self) -> None:
        """Closes the window (a second call does nothing)."""
        if self._surface is not None:
            self._pygame.display.quit()
            self._surface = None
