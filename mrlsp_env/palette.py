"""The camera's palette: the colours the robots' panoramas are drawn in.

It is part of what the robots observe (the env's observation spec), so it is defined here
and not taken from the top-down pictures (:data:`mrlsp_env.render.SEMANTIC_RGB`):
recolouring a picture must not change the panoramas that the shipped networks and
policies were trained on. The values equal the picture palette's today; the golden
transcripts (``tests/golden/``) pin the panorama bytes, and :mod:`mrlsp_env.sensing`
draws with them.
"""

from __future__ import annotations

from mrlsp_env.maps.world import Semantic

__all__ = [
    "CAMERA_APPROACH_WALL",
    "CAMERA_CEILING_RGB",
    "CAMERA_FACING_WALLS",
    "CAMERA_FLOOR_RGB",
    "CAMERA_WALL_RGB",
    "RGB",
]

RGB = tuple[int, int, int]

#: Wall colour of each solid class, as seen by the camera (the map's outer border dark,
#: hallway walls grey, room walls tan, tables brown).
CAMERA_WALL_RGB: dict[Semantic, RGB] = {
    Semantic.OUTSIDE: (40, 40, 46),
    Semantic.CLUTTER: (120, 72, 35),
    Semantic.HALLWAY_WALL: (105, 105, 110),
    Semantic.ROOM_WALL: (176, 138, 88),
    Semantic.MAZE_WALL: (70, 70, 90),
}

#: Floor colour of each free class, all lighter than the walls around them (the maze's
#: guide path stays green).
CAMERA_FLOOR_RGB: dict[Semantic, RGB] = {
    Semantic.HALLWAY: (205, 205, 205),
    Semantic.ROOM: (238, 222, 190),
    Semantic.DOOR: (150, 110, 200),
    Semantic.MAZE_FLOOR: (225, 225, 225),
    Semantic.MAZE_PATH: (60, 180, 75),
}

#: Colour of the ceiling (unshaded).
CAMERA_CEILING_RGB: RGB = (236, 238, 244)

#: Wall classes whose colour depends on the side they are seen from.
CAMERA_FACING_WALLS: frozenset[Semantic] = frozenset({Semantic.HALLWAY_WALL, Semantic.ROOM_WALL})

#: For the class of the last free cell before a facing wall: the wall class to draw. Walls
#: seen from a room look like room walls, walls seen from a hallway or a door like
#: hallway walls, from either side of the wall.
CAMERA_APPROACH_WALL: dict[Semantic, Semantic] = {
    Semantic.ROOM: Semantic.ROOM_WALL,
    Semantic.HALLWAY: Semantic.HALLWAY_WALL,
    Semantic.DOOR: Semantic.HALLWAY_WALL,
}
