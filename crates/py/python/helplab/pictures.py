"""Pictures of HELP's states: what ``render_mode="rgb_array"`` returns, drawn with numpy alone.

One job: :func:`draw` turns a domain's layout (:meth:`helplab.Domain.layout`) and a state's parts
(:meth:`helplab.Domain.state_parts`) into a ``uint8`` array of shape ``(height, width, 3)``.
Every picture of a domain has the same size, and two different states never give the same
picture. What each shows:

* Taxi (5x5 and 10x10): the grid inside a dark frame, the walls (``|`` of the map) as thick bars,
  each stand as a pad of its colour (Gymnasium's red, green, yellow and blue on the 5x5 map),
  the destination as a black frame inside its cell, a waiting passenger as a white disc in the
  top-right corner of its stand's cell, and the taxi as an orange car in the lower half of its
  cell, with the passenger's white disc inside it while it rides.
* The combination lock: one slot per tumbler with its knob up (1) or down (0); under each
  tumbler of the combination a notch on the side of its required value, green while it is set
  right and red while it is wrong (grey bars under the others); a band on top, green when the
  lock opens, dark red while it does not.
* The robot taxi: the 5 x 5 table, north up, with the four corner stands; the robot as a disc with
  a white wedge pointing along its heading (12 headings of 30 degrees); the passenger and
  destination as for Taxi.
* The highway: grass on the two off-road columns, the three lanes with dashed lines between
  them, the oncoming cars in red, the agent in blue in the bottom row, a crash (a car in the
  agent's cell) as an orange cell with the agent inside.
* A user's own MDP (``Domain.from_arrays``): one square per state, the current one dark.

The geometry is exported (``TAXI_CELL``, :func:`taxi_cell_box`, :func:`robot_cell_box`,
:func:`highway_cell_box`) so that tests can point at a cell.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = [
    "draw",
    "stand_colour",
    "taxi_cell_box",
    "robot_cell_box",
    "highway_cell_box",
    "STAND_COLOURS",
    "TAXI_CELL",
    "TAXI_MARGIN",
]

Colour = tuple[int, int, int]

CANVAS: Colour = (250, 250, 246)  # Gymnasium's Taxi canvas colour
FRAME: Colour = (60, 60, 60)
GRID_LINE: Colour = (214, 214, 208)
WALL: Colour = (30, 30, 30)
BLACK: Colour = (0, 0, 0)
WHITE: Colour = (255, 255, 255)
TAXI_BODY: Colour = (255, 140, 0)
ROBOT_BODY: Colour = (70, 70, 90)

# The stands' colours by letter: Gymnasium's `locs_colors` for R, G, Y, B, then the 10x10 map's.
STAND_COLOURS: dict[str, Colour] = {
    "R": (255, 0, 0),
    "G": (0, 255, 0),
    "Y": (255, 255, 0),
    "B": (0, 0, 255),
    "C": (0, 255, 255),
    "M": (255, 0, 255),
    "E": (150, 150, 150),
    "O": (255, 165, 0),
}
_SPARE_COLOURS: list[Colour] = [(128, 0, 128), (0, 128, 128), (128, 128, 0), (165, 42, 42), (255, 192, 203)]

TAXI_CELL = 48
"""Side of a Taxi cell in pixels."""
TAXI_MARGIN = 8
"""Width of the frame around the Taxi grid in pixels."""
_WALL_WIDTH = 6


def draw(layout: dict[str, Any], parts: dict[str, Any]) -> np.ndarray:
    """The picture of a state: ``layout`` from ``Domain.layout()``, ``parts`` from
    ``Domain.state_parts(state)``; a new ``uint8`` array of shape ``(height, width, 3)``."""
    kind = layout["kind"]
    if kind == "taxi":
        return _taxi(layout, parts)
    if kind == "lock":
        return _lock(layout, parts)
    if kind == "robot-taxi":
        return _robot_taxi(layout, parts)
    if kind == "highway":
        return _highway(layout, parts)
    if kind == "tabular":
        return _tabular(layout, parts)
    raise ValueError(f"no picture for a domain of kind {kind!r}")


def stand_colour(letter: str, index: int) -> Colour:
    """The colour of a stand: its letter's (``STAND_COLOURS``), else a spare one by index."""
    return STAND_COLOURS.get(letter, _SPARE_COLOURS[index % len(_SPARE_COLOURS)])


# ---------------------------------------------------------------- primitives (in place, clipped)


def _canvas(height: int, width: int, colour: Colour) -> np.ndarray:
    image = np.empty((height, width, 3), dtype=np.uint8)
    image[:] = colour
    return image


def _rect(image: np.ndarray, y0: float, x0: float, y1: float, x1: float, colour: Colour) -> None:
    """Fills rows y0..y1 and columns x0..x1 (end exclusive, rounded)."""
    image[int(round(y0)) : int(round(y1)), int(round(x0)) : int(round(x1))] = colour


def _outline(image: np.ndarray, y0: float, x0: float, y1: float, x1: float, width: float, colour: Colour) -> None:
    _rect(image, y0, x0, y0 + width, x1, colour)
    _rect(image, y1 - width, x0, y1, x1, colour)
    _rect(image, y0, x0, y1, x0 + width, colour)
    _rect(image, y0, x1 - width, y1, x1, colour)


def _grid(image: np.ndarray, y0: int, x0: int, y1: int, x1: int) -> tuple[np.ndarray, np.ndarray]:
    """Pixel-centre coordinates of a box, for the shape masks."""
    ys, xs = np.mgrid[y0:y1, x0:x1]
    return ys + 0.5, xs + 0.5


def _disc(image: np.ndarray, cy: float, cx: float, radius: float, colour: Colour) -> None:
    y0, y1 = max(0, int(cy - radius - 1)), min(image.shape[0], int(cy + radius + 2))
    x0, x1 = max(0, int(cx - radius - 1)), min(image.shape[1], int(cx + radius + 2))
    ys, xs = _grid(image, y0, x0, y1, x1)
    inside = (ys - cy) ** 2 + (xs - cx) ** 2 <= radius**2
    image[y0:y1, x0:x1][inside] = colour


def _ringed_disc(image: np.ndarray, cy: float, cx: float, radius: float, fill: Colour, ring: Colour) -> None:
    _disc(image, cy, cx, radius, ring)
    _disc(image, cy, cx, radius - 2, fill)


def _triangle(image: np.ndarray, points: list[tuple[float, float]], colour: Colour) -> None:
    """Fills the triangle of three ``(y, x)`` points."""
    ys_p = [p[0] for p in points]
    xs_p = [p[1] for p in points]
    y0, y1 = max(0, int(min(ys_p))), min(image.shape[0], int(max(ys_p)) + 2)
    x0, x1 = max(0, int(min(xs_p))), min(image.shape[1], int(max(xs_p)) + 2)
    ys, xs = _grid(image, y0, x0, y1, x1)
    (ay, ax), (by, bx), (cy, cx) = points

    def side(py, px, qy, qx):
        return (qx - px) * (ys - py) - (qy - py) * (xs - px)

    d1, d2, d3 = side(ay, ax, by, bx), side(by, bx, cy, cx), side(cy, cx, ay, ax)
    inside = ((d1 >= 0) & (d2 >= 0) & (d3 >= 0)) | ((d1 <= 0) & (d2 <= 0) & (d3 <= 0))
    image[y0:y1, x0:x1][inside] = colour


# ---------------------------------------------------------------- Taxi


def taxi_cell_box(row: int, col: int) -> tuple[int, int, int, int]:
    """The pixel box ``(y0, x0, y1, x1)`` of a Taxi cell (end exclusive)."""
    y0 = TAXI_MARGIN + row * TAXI_CELL
    x0 = TAXI_MARGIN + col * TAXI_CELL
    return y0, x0, y0 + TAXI_CELL, x0 + TAXI_CELL


def _passenger_centre(y0: float, x0: float, cell: float) -> tuple[float, float, float]:
    return y0 + 0.27 * cell, x0 + 0.72 * cell, 0.17 * cell


def _car(image: np.ndarray, y0: float, x0: float, cell: float, body: Colour, rider: bool) -> None:
    """A car in the lower half of a cell: a black-edged body, wheels, the rider's disc."""
    top, bottom = y0 + 0.50 * cell, y0 + 0.86 * cell
    left, right = x0 + 0.10 * cell, x0 + 0.90 * cell
    _rect(image, bottom - 2, left + 0.12 * cell, bottom + 0.08 * cell, left + 0.30 * cell, BLACK)
    _rect(image, bottom - 2, right - 0.30 * cell, bottom + 0.08 * cell, right - 0.12 * cell, BLACK)
    _rect(image, top, left, bottom, right, BLACK)
    _rect(image, top + 2, left + 2, bottom - 2, right - 2, body)
    if rider:
        _ringed_disc(image, (top + bottom) / 2, (left + right) / 2, 0.15 * cell, WHITE, BLACK)


def _taxi(layout: dict[str, Any], parts: dict[str, Any]) -> np.ndarray:
    n_rows, n_cols = layout["n_rows"], layout["n_cols"]
    rows: list[str] = layout["rows"]  # with the +---+ frame lines, as Gymnasium's MAP
    stands = layout["stands"]
    c, m = TAXI_CELL, TAXI_MARGIN
    image = _canvas(n_rows * c + 2 * m, n_cols * c + 2 * m, CANVAS)
    _outline(image, 0, 0, image.shape[0], image.shape[1], m, FRAME)
    for k in range(1, n_cols):
        _rect(image, m, m + k * c, m + n_rows * c, m + k * c + 1, GRID_LINE)
    for r in range(1, n_rows):
        _rect(image, m + r * c, m, m + r * c + 1, m + n_cols * c, GRID_LINE)
    for index, (letter, row, col) in enumerate(stands):
        y0, x0, y1, x1 = taxi_cell_box(row, col)
        _rect(image, y0 + 3, x0 + 3, y1 - 2, x1 - 2, stand_colour(letter, index))
    # Walls: a '|' at position 2k of a grid row lies west of column k (k = 1 .. n_cols - 1 inside).
    for row in range(n_rows):
        line = rows[1 + row]
        for k in range(1, n_cols):
            if line[2 * k] == "|":
                x = m + k * c
                _rect(image, m + row * c - 1, x - _WALL_WIDTH / 2, m + (row + 1) * c + 1, x + _WALL_WIDTH / 2, WALL)
    destination = stands[parts["destination"]]
    y0, x0, y1, x1 = taxi_cell_box(destination[1], destination[2])
    _outline(image, y0 + 8, x0 + 8, y1 - 7, x1 - 7, 4, BLACK)
    passenger = parts["passenger"]
    if passenger < len(stands):
        _, prow, pcol = stands[passenger]
        py0, px0, _, _ = taxi_cell_box(prow, pcol)
        cy, cx, radius = _passenger_centre(py0, px0, c)
        _ringed_disc(image, cy, cx, radius, WHITE, BLACK)
    ty0, tx0, _, _ = taxi_cell_box(parts["row"], parts["col"])
    _car(image, ty0, tx0, c, TAXI_BODY, rider=passenger == len(stands))
    return image


# ---------------------------------------------------------------- combination lock

LOCK_SLOT = 40
LOCK_GAP = 12
LOCK_TOP = 40
LOCK_HEIGHT = 120
_OPEN: Colour = (40, 170, 60)
_CLOSED: Colour = (150, 30, 30)
_RIGHT: Colour = (40, 170, 60)
_WRONG: Colour = (220, 40, 40)
_IRRELEVANT: Colour = (190, 190, 190)
_SLOT: Colour = (90, 90, 100)
_KNOB: Colour = (235, 200, 60)


def _lock(layout: dict[str, Any], parts: dict[str, Any]) -> np.ndarray:
    n = layout["n_tumblers"]
    required = dict(layout["combination"])
    tumblers = parts["tumblers"]
    width = LOCK_GAP + n * (LOCK_SLOT + LOCK_GAP)
    height = LOCK_TOP + LOCK_HEIGHT + 40
    image = _canvas(height, width, CANVAS)
    _rect(image, 8, 8, LOCK_TOP - 8, width - 8, _OPEN if parts["open"] else _CLOSED)
    for i in range(n):
        x0 = LOCK_GAP + i * (LOCK_SLOT + LOCK_GAP)
        y0 = LOCK_TOP
        _rect(image, y0, x0, y0 + LOCK_HEIGHT, x0 + LOCK_SLOT, _SLOT)
        half = LOCK_HEIGHT / 2
        knob_top = y0 + 6 if tumblers[i] else y0 + half + 6
        _rect(image, knob_top, x0 + 6, knob_top + half - 12, x0 + LOCK_SLOT - 6, _KNOB)
        below = y0 + LOCK_HEIGHT + 8
        if i in required:
            colour = _RIGHT if bool(tumblers[i]) == bool(required[i]) else _WRONG
            _rect(image, below, x0, below + 8, x0 + LOCK_SLOT, colour)
            # The notch sits on the side of the required value: left for 0, right for 1.
            nx = x0 + LOCK_SLOT / 2 if required[i] else x0
            _rect(image, below + 8, nx, below + 20, nx + LOCK_SLOT / 2, colour)
        else:
            _rect(image, below, x0, below + 8, x0 + LOCK_SLOT, _IRRELEVANT)
    return image


# ---------------------------------------------------------------- robot taxi

ROBOT_CELL = 64
ROBOT_MARGIN = 8


def robot_cell_box(x: int, y: int, grid_size: int = 5) -> tuple[int, int, int, int]:
    """The pixel box ``(y0, x0, y1, x1)`` of the robot taxi's cell ``(x, y)`` (y = 0 at the
    bottom, north up)."""
    top = ROBOT_MARGIN + (grid_size - 1 - y) * ROBOT_CELL
    left = ROBOT_MARGIN + x * ROBOT_CELL
    return top, left, top + ROBOT_CELL, left + ROBOT_CELL


def _robot_taxi(layout: dict[str, Any], parts: dict[str, Any]) -> np.ndarray:
    size, n_headings, stands = layout["grid_size"], layout["n_headings"], layout["stands"]
    c, m = ROBOT_CELL, ROBOT_MARGIN
    image = _canvas(size * c + 2 * m, size * c + 2 * m, CANVAS)
    _outline(image, 0, 0, image.shape[0], image.shape[1], m, FRAME)
    for k in range(1, size):
        _rect(image, m, m + k * c, m + size * c, m + k * c + 1, GRID_LINE)
        _rect(image, m + k * c, m, m + k * c + 1, m + size * c, GRID_LINE)
    for index, (letter, sx, sy) in enumerate(stands):
        y0, x0, y1, x1 = robot_cell_box(sx, sy, size)
        _rect(image, y0 + 3, x0 + 3, y1 - 2, x1 - 2, stand_colour(letter, index))
    _, dx, dy = stands[parts["destination"]]
    y0, x0, y1, x1 = robot_cell_box(dx, dy, size)
    _outline(image, y0 + 8, x0 + 8, y1 - 7, x1 - 7, 4, BLACK)
    passenger = parts["passenger"]
    if passenger < len(stands):
        _, px, py = stands[passenger]
        py0, px0, _, _ = robot_cell_box(px, py, size)
        cy, cx, radius = _passenger_centre(py0, px0, c)
        _ringed_disc(image, cy, cx, radius * 0.8, WHITE, BLACK)
    y0, x0, y1, x1 = robot_cell_box(parts["x"], parts["y"], size)
    cy, cx, radius = (y0 + y1) / 2, (x0 + x1) / 2, 0.36 * c
    _disc(image, cy, cx, radius, BLACK)
    _disc(image, cy, cx, radius - 2, ROBOT_BODY)
    angle = 2 * math.pi * parts["heading"] / n_headings  # counter-clockwise from east
    uy, ux = -math.sin(angle), math.cos(angle)  # image rows grow southwards
    tip = (cy + uy * (radius - 3), cx + ux * (radius - 3))
    base = (cy - uy * 0.55 * radius, cx - ux * 0.55 * radius)
    half = 0.3 * radius
    left = (base[0] - ux * half, base[1] + uy * half)
    right = (base[0] + ux * half, base[1] - uy * half)
    _triangle(image, [tip, left, right], WHITE)
    if passenger == len(stands):
        _ringed_disc(image, cy - uy * 0.1 * radius, cx - ux * 0.1 * radius, 0.2 * radius, _KNOB, BLACK)
    return image


# ---------------------------------------------------------------- highway

HIGHWAY_CELL_WIDTH = 48
HIGHWAY_CELL_HEIGHT = 56
_GRASS: Colour = (70, 150, 60)
_ROAD: Colour = (85, 85, 90)
_LANE_LINE: Colour = (240, 240, 240)
_ONCOMING: Colour = (210, 40, 40)
_AGENT: Colour = (40, 90, 220)
_CRASH: Colour = (255, 150, 0)


def highway_cell_box(row: int, column: int) -> tuple[int, int, int, int]:
    """The pixel box ``(y0, x0, y1, x1)`` of a highway cell (row 0 at the top)."""
    y0, x0 = row * HIGHWAY_CELL_HEIGHT, column * HIGHWAY_CELL_WIDTH
    return y0, x0, y0 + HIGHWAY_CELL_HEIGHT, x0 + HIGHWAY_CELL_WIDTH


def _vehicle(image: np.ndarray, box: tuple[int, int, int, int], colour: Colour) -> None:
    y0, x0, y1, x1 = box
    w, h = x1 - x0, y1 - y0
    _rect(image, y0 + 0.12 * h, x0 + 0.2 * w, y1 - 0.12 * h, x1 - 0.2 * w, BLACK)
    _rect(image, y0 + 0.12 * h + 2, x0 + 0.2 * w + 2, y1 - 0.12 * h - 2, x1 - 0.2 * w - 2, colour)


def _highway(layout: dict[str, Any], parts: dict[str, Any]) -> np.ndarray:
    n_rows, n_columns = layout["n_rows"], layout["n_columns"]
    w, h = HIGHWAY_CELL_WIDTH, HIGHWAY_CELL_HEIGHT
    image = _canvas(n_rows * h, n_columns * w, _GRASS)
    _rect(image, 0, w, n_rows * h, (n_columns - 1) * w, _ROAD)
    _rect(image, 0, w - 2, n_rows * h, w + 2, _LANE_LINE)
    _rect(image, 0, (n_columns - 1) * w - 2, n_rows * h, (n_columns - 1) * w + 2, _LANE_LINE)
    for k in range(2, n_columns - 1):
        for row in range(n_rows):
            _rect(image, row * h + 0.25 * h, k * w - 1, row * h + 0.75 * h, k * w + 1, _LANE_LINE)
    agent_box = highway_cell_box(n_rows - 1, parts["column"])
    for row, lane in parts["cars"]:
        _vehicle(image, highway_cell_box(row, lane + 1), _ONCOMING)
    if parts["collision"]:
        _rect(image, *agent_box, _CRASH)
    y0, x0, y1, x1 = agent_box
    _vehicle(image, (y0 + 6, x0 + 6, y1 - 6, x1 - 6), _AGENT)
    return image


# ---------------------------------------------------------------- a user's tabular MDP

TABULAR_CELL = 16
_TABULAR_WIDTH = 1024  # at most, in pixels: large MDPs get smaller squares


def _tabular(layout: dict[str, Any], parts: dict[str, Any]) -> np.ndarray:
    n = layout["n_states"]
    side = max(1, math.ceil(math.sqrt(n)))
    rows = math.ceil(n / side)
    c = max(2, min(TABULAR_CELL, _TABULAR_WIDTH // side))
    gap = 1 if c < 8 else 2
    image = _canvas(rows * c + gap, side * c + gap, CANVAS)
    # Every square light, then the current one dark.
    for r in range(rows):
        last = min(side, n - r * side)
        _rect(image, gap + r * c, gap, (r + 1) * c, last * c, GRID_LINE)
        for k in range(1, last):
            _rect(image, gap + r * c, k * c, (r + 1) * c, k * c + gap, CANVAS)
    r, k = divmod(parts["state"], side)
    _rect(image, gap + r * c, gap + k * c, (r + 1) * c, (k + 1) * c, FRAME)
    return image
