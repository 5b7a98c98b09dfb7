"""The MJCF of a scene's polygon obstacles: each convex piece extruded with trimesh to the
obstacle's height as an inline mesh asset and one collision geom, its material by kind."""

from __future__ import annotations

from parksuite.models.deferred import Deferred
from parksuite.models.mjcf.text import xml_text
from parksuite.models.scenario import Box, Scenario
from parksuite.models.scene import shapely

trimesh = Deferred("trimesh")  # 0.1 s; only the meshes need it


KIND_MATERIAL = {"car": "parked", "wall": "wall", "kerb": "kerb", "obstacle": "block"}


def geom_names(obstacle) -> list[str]:
    """The collision geoms of one obstacle in the scene: a box's own name (and its cabin, for
    a parked neighbour of the slot builder), or one per convex piece of a polygon."""
    if isinstance(obstacle, Box):
        return [obstacle.name]
    pieces = obstacle.pieces
    return [obstacle.name] if len(pieces) == 1 else [f"{obstacle.name}_p{k}"
                                                     for k in range(len(pieces))]


def _piece_mesh(name: str, piece, height: float) -> tuple[str, str]:
    """A convex piece extruded to ``height`` with trimesh: its ``<mesh>`` asset (vertices and
    faces inline) and its geom."""
    prism = trimesh.creation.extrude_polygon(shapely.Polygon(piece), height)
    verts = " ".join(f"{c:.12g}" for p in prism.vertices for c in p)  # mm would show
    faces = " ".join(" ".join(str(int(i)) for i in f) for f in prism.faces)
    return (f'    <mesh name="{xml_text(name)}_mesh" vertex="{verts}" face="{faces}"/>',
            f'    <geom name="{xml_text(name)}" class="obstacle" type="mesh" '
            f'mesh="{xml_text(name)}_mesh"')


def polygon_obstacles(scenario: Scenario, max_height_m: float) -> tuple[list[str], list[str]]:
    """The mesh assets and geoms of the scenario's polygon obstacles, coloured by kind; a wall
    is drawn at most ``max_height_m`` (m) tall."""
    assets, geoms = [], []
    for ob in scenario.obstacles():
        if isinstance(ob, Box):
            continue
        height = min(ob.height_m, max_height_m)
        for gname, piece in zip(geom_names(ob), ob.pieces, strict=True):
            asset, geom = _piece_mesh(gname, piece, height)
            assets.append(asset)
            geoms.append(f'{geom} material="{KIND_MATERIAL[ob.kind.value]}"/>')
    return assets, geoms
