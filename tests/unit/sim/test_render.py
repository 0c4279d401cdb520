"""Tests of the house renderer (semnav.sim.render) and its geometry (semnav.sim.meshes).

GL tests skip when no headless EGL context can be made; the geometry tests always run.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import Polygon

from semnav.categories import ALL_CATEGORIES, SEMANTIC_ID
from semnav.datatypes import CameraSpec, Pose2D
from semnav.errors import RendererUnavailable
from semnav.sim import meshes
from semnav.sim.house import House, HouseObject, Opening, Room, Wall
from semnav.sim.meshes import MeshBuilder, add_object, build_house_mesh, triangulate_polygon
from semnav.sim.render import RenderConfig, Renderer, create_egl_context

SMALL = CameraSpec(width=320, height=240)


# ----------------------------------------------------------------------------- houses
def box_walls(x0: float, y0: float, x1: float, y1: float, **openings: tuple[Opening, ...]) -> tuple[Wall, ...]:
    """Four walls around a rectangle (south, east, north, west), with optional openings per side."""
    corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    names = ["south", "east", "north", "west"]
    return tuple(Wall(n, corners[i], corners[(i + 1) % 4], openings=openings.get(n, ())) for i, n in enumerate(names))


def single_room(objects: tuple[HouseObject, ...] = (), size: tuple[float, float] = (6.0, 4.0)) -> House:
    """One living room [0, sx] x [0, sy], walls 0.1 m thick and 2.5 m tall centred on its edges."""
    sx, sy = size
    room = Room("r0", "living_room", ((0, 0), (sx, 0), (sx, sy), (0, sy)))
    return House("single", (room,), box_walls(0, 0, sx, sy), objects).validate()


def two_rooms() -> House:
    """Bedroom A = [0, 4] x [0, 4] and living room B = [4, 8] x [0, 4].

    The wall x = 4 has a door at y in [1.5, 2.5]; A's west wall (x = 0) has a window at
    y in [1.5, 2.5], z in [0.5, 1.8].
    """
    rooms = (
        Room("A", "bedroom", ((0, 0), (4, 0), (4, 4), (0, 4))),
        Room("B", "living_room", ((4, 0), (8, 0), (8, 4), (4, 4))),
    )
    walls = (
        Wall("south", (0, 0), (8, 0)),
        Wall("east", (8, 0), (8, 4)),
        Wall("north", (8, 4), (0, 4)),
        # runs from (0, 4) down to (0, 0): offset s is 4 - y, so the window y in [1.5, 2.5] is s in [1.5, 2.5]
        Wall("west", (0, 4), (0, 0), openings=(Opening("win", "window", 1.5, 2.5, 0.5, 1.8),)),
        Wall("mid", (4, 0), (4, 4), openings=(Opening("door", "door", 1.5, 2.5, 0.0, 2.1, ("A", "B")),),
             rooms=("A", "B")),
    )
    objects = (
        HouseObject(11, "bed", (1.5, 3.0, 0.5), (2.0, 1.4, 1.0), 0.0, "A"),
        HouseObject(12, "chair", (6.0, 1.0, 0.45), (0.5, 0.5, 0.9), 0.0, None),
    )
    return House("two", rooms, walls, objects).validate()


@pytest.fixture(scope="module")
def gl() -> None:
    """Skip GL tests (once for the module) when no EGL context can be made."""
    try:
        ctx = create_egl_context()
    except RendererUnavailable as e:
        pytest.skip(f"no headless OpenGL: {e}")
    ctx.release()


def pixel_centre_rows(cam: CameraSpec) -> np.ndarray:
    return np.arange(cam.height) + 0.5


# ----------------------------------------------------------------------------- GL tests
def test_wall_depth_is_metric_z_depth(gl: None) -> None:
    cam = SMALL
    with Renderer(single_room(), cam) as r:
        # the east wall's inner face is at x = 6 - 0.05 = 5.95: 2.0 m ahead of x = 3.95
        f = r.render(Pose2D(3.95, 2.0, 0.0))
    assert f.rgb.shape == (240, 320, 3) and f.rgb.dtype == np.uint8
    assert f.depth.dtype == np.float32 and f.semantic.dtype == np.int32
    assert abs(float(f.depth[120, 160]) - 2.0) < 0.01
    # the wall meets the floor at v = cy + fy * 0.88 / 2.0 (~205.4); above it the fronto-parallel
    # wall fills every column (half-width seen at 2 m: 2 tan(39.5 deg) = 1.65 m < 2 m)
    wall_rows = slice(0, 200)
    assert np.all(f.semantic[wall_rows] == SEMANTIC_ID["wall"])
    assert np.max(np.abs(f.depth[wall_rows] - 2.0)) < 0.01
    assert np.all(f.room[wall_rows] == 0) and np.all(f.instance[wall_rows] == 0)
    # the floor below: a ray through row v hits z = 0 at z-depth h * fy / (v - cy)
    v = pixel_centre_rows(cam)[212:]
    expect = cam.height_m * cam.fy / (v - cam.cy)
    assert np.all(f.semantic[212:] == SEMANTIC_ID["floor"])
    np.testing.assert_allclose(f.depth[212:, 160], expect, rtol=2e-3)


def test_row_zero_is_the_top_and_ceiling_switch(gl: None) -> None:
    house = single_room()
    pose = Pose2D(0.5, 2.0, 0.0)
    with Renderer(house, SMALL) as r:
        f = r.render(pose)
    assert f.semantic[0, 160] == SEMANTIC_ID["ceiling"]
    assert f.semantic[-1, 160] == SEMANTIC_ID["floor"]
    # the ceiling at 2.5 m is 1.62 m above the camera, seen at z-depth 1.62 * fy / (cy - v)
    v = 0.5
    assert abs(float(f.depth[0, 160]) - 1.62 * SMALL.fy / (SMALL.cy - v)) < 0.01
    with Renderer(house, SMALL, RenderConfig(ceiling=False)) as r:
        g = r.render(pose)
    assert g.semantic[0, 160] == -1 and np.isinf(g.depth[0, 160]) and g.room[0, 160] == -1
    assert tuple(g.rgb[0, 160]) == RenderConfig().background


def test_object_pixels_carry_category_instance_and_room(gl: None) -> None:
    house = two_rooms()
    with Renderer(house, SMALL) as r:
        # the chair (room B, room_id None -> found by position) seen from its front (+x side)
        f = r.render(Pose2D(7.5, 1.0, math.pi))
        bed = r.render(Pose2D(3.5, 3.0, math.pi))
    mask = f.instance == 12
    assert mask.sum() > 500
    assert np.all(f.semantic[mask] == SEMANTIC_ID["chair"])
    assert np.all(f.room[mask] == 1)
    # the chair's seat is 1.5 m - 0.25 m = 1.25 m ahead at most, and within its 0.5 m box
    assert np.all((f.depth[mask] > 1.2) & (f.depth[mask] < 1.8))
    bmask = bed.instance == 11
    assert bmask.sum() > 1000
    assert np.all(bed.semantic[bmask] == SEMANTIC_ID["bed"]) and np.all(bed.room[bmask] == 0)
    # its foot (+x end at x = 2.5) is 1.0 m ahead; row 200 looks at z = 0.88 - 80.5 / fy ~ 0.47 m there,
    # on the blanket's front face (z in [0.24, 0.6])
    assert abs(float(bed.depth[200, 160]) - 1.0) < 0.01
    assert bed.instance[200, 160] == 11


def test_plain_box_front_face_depth_and_labels(gl: None) -> None:
    box = HouseObject(7, "other", (3.5, 2.0, 0.6), (0.4, 1.0, 1.2), 0.0)
    with Renderer(single_room((box,)), SMALL) as r:
        f = r.render(Pose2D(1.3, 2.0, 0.0))  # front face at x = 3.3: 2.0 m ahead
    assert f.instance[120, 160] == 7 and f.semantic[120, 160] == SEMANTIC_ID["other"] and f.room[120, 160] == 0
    rows, cols = np.nonzero(f.instance == 7)
    assert np.max(np.abs(f.depth[rows, cols] - 2.0)) < 0.01
    # its 1.0 m width at 2.0 m spans fx * 0.5 columns either side of the centre
    half = SMALL.fx * 0.5 / 2.0
    assert abs(cols.min() - (SMALL.cx - half)) <= 1.0 and abs(cols.max() + 1 - (SMALL.cx + half)) <= 1.0
    # and it stands on the floor up to 1.2 m: the top edge at v = cy - fy * (1.2 - 0.88) / 2
    top = SMALL.cy - SMALL.fy * (1.2 - SMALL.height_m) / 2.0
    assert abs(rows.min() - top) <= 1.0


def test_field_of_view_matches_hfov(gl: None) -> None:
    cam = CameraSpec()  # 640x480, hfov 79 deg
    eye = (1.0, 3.0)
    dist = 3.0
    bearings = {21: cam.hfov / 2 - 0.05, 22: -(cam.hfov / 2 - 0.05)}  # left positive
    posts = tuple(
        HouseObject(i, "other", (eye[0] + dist * math.cos(b), eye[1] + dist * math.sin(b), 1.0), (0.04, 0.04, 2.0), b)
        for i, b in bearings.items()
    )
    with Renderer(single_room(posts, size=(8.0, 6.0)), cam) as r:
        f = r.render(Pose2D(eye[0], eye[1], 0.0))
    row = int(cam.cy)
    for i, b in bearings.items():
        cols = np.nonzero(f.instance[row] == i)[0]
        assert len(cols) > 0, f"post {i} not visible"
        predicted = cam.cx - cam.fx * math.tan(b)  # pinhole column of the post centre
        assert abs(cols.mean() + 0.5 - predicted) < 1.5
    # the left post is near the left edge, the right one near the right edge
    assert np.nonzero(f.instance[row] == 21)[0].max() < 40
    assert np.nonzero(f.instance[row] == 22)[0].min() > cam.width - 40


def test_frames_are_deterministic_and_load_house_reuses_the_context(gl: None) -> None:
    a, b = two_rooms(), single_room()
    pose = Pose2D(2.0, 2.0, 0.3)
    with Renderer(a, SMALL) as r:
        f1 = r.render(pose)
        f2 = r.render(pose)
        r.load_house(b)
        g1 = r.render(Pose2D(1.0, 1.0, 0.5))
        r.load_house(a)
        f3 = r.render(pose)
    with Renderer(b, SMALL) as r2:
        g2 = r2.render(Pose2D(1.0, 1.0, 0.5))
    for name in ("rgb", "depth", "semantic", "instance", "room"):
        assert np.array_equal(getattr(f1, name), getattr(f2, name)), name
        assert np.array_equal(getattr(f1, name), getattr(f3, name)), name
        assert np.array_equal(getattr(g1, name), getattr(g2, name)), name
    assert not np.array_equal(f1.rgb, g1.rgb)


def test_two_live_renderers_do_not_interfere(gl: None) -> None:
    pa, pb = Pose2D(2.0, 2.0, 0.3), Pose2D(1.0, 1.0, 0.5)
    with Renderer(two_rooms(), SMALL) as ra:
        fa = ra.render(pa)
        with Renderer(single_room(), CameraSpec(width=160, height=120)) as rb:
            fb = rb.render(pb)
            fa2 = ra.render(pa)
            fb2 = rb.render(pb)
    assert np.array_equal(fa.rgb, fa2.rgb) and np.array_equal(fa.semantic, fa2.semantic)
    assert np.array_equal(fb.rgb, fb2.rgb) and fb.rgb.shape == (120, 160, 3)


def test_window_shows_nothing_door_shows_next_room(gl: None) -> None:
    house = two_rooms()
    with Renderer(house, SMALL) as r:
        win = r.render(Pose2D(2.0, 2.0, math.pi))   # at the window in A's west wall
        door = r.render(Pose2D(2.0, 2.0, 0.0))      # through the door into B
        wall_a = r.render(Pose2D(2.0, 0.8, 0.0))    # the shared wall, seen from A
        wall_b = r.render(Pose2D(6.0, 0.4, math.pi))  # ... and from B
    c = (120, 160)
    assert np.isinf(win.depth[c]) and win.semantic[c] == -1 and win.instance[c] == -1 and win.room[c] == -1
    assert tuple(win.rgb[c]) == RenderConfig().background
    # the window's sides are labelled "window", 1.95 .. 2.05 m away (the wall is 0.1 m thick)
    wmask = win.semantic == SEMANTIC_ID["window"]
    assert wmask.sum() > 0 and np.all((win.depth[wmask] > 1.94) & (win.depth[wmask] < 2.06))
    # through the door: B's east wall, inner face at x = 7.95
    assert door.semantic[c] == SEMANTIC_ID["wall"] and door.room[c] == 1
    assert abs(float(door.depth[c]) - 5.95) < 0.01
    dmask = door.semantic == SEMANTIC_ID["door_frame"]
    assert dmask.sum() > 0 and np.all((door.depth[dmask] > 1.94) & (door.depth[dmask] < 2.06))
    # one wall, two faces: each labelled with the room it faces
    assert wall_a.semantic[c] == SEMANTIC_ID["wall"] and wall_a.room[c] == 0 and abs(wall_a.depth[c] - 1.95) < 0.01
    assert wall_b.semantic[c] == SEMANTIC_ID["wall"] and wall_b.room[c] == 1 and abs(wall_b.depth[c] - 1.95) < 0.01


def test_label_frames_view(gl: None) -> None:
    house = two_rooms()
    with Renderer(house, SMALL) as r:
        f = r.render(Pose2D(2.0, 2.0, 0.0))
    lf = f.label_frames(tuple(rm.room_type for rm in house.rooms))
    assert lf.room_types == ("bedroom", "living_room") and lf.semantic is f.semantic and lf.depth_m is f.depth


def test_closed_renderer_refuses(gl: None) -> None:
    r = Renderer(single_room(), SMALL)
    r.close()
    r.close()  # idempotent
    with pytest.raises(RendererUnavailable):
        r.render(Pose2D(1.0, 1.0, 0.0))


# ----------------------------------------------------------------------------- no-EGL path
def test_missing_egl_raises_one_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    import moderngl

    calls: list[dict[str, str]] = []

    def fail(**kwargs: str) -> None:
        calls.append(kwargs)
        raise Exception(f"{kwargs.get('libegl', 'libEGL.so')}: cannot open shared object file")

    monkeypatch.setattr(moderngl, "create_standalone_context", fail)
    with pytest.raises(RendererUnavailable) as info:
        Renderer(single_room(), SMALL)
    msg = str(info.value)
    assert "EGL" in msg and "apt install libegl1 libgl1-mesa-dri" in msg
    assert calls == [{"backend": "egl"}, {"backend": "egl", "libegl": "libEGL.so.1"}]


def test_falls_back_to_versioned_libegl(monkeypatch: pytest.MonkeyPatch) -> None:
    import moderngl

    class FakeContext:
        version_code = 450

    def first_fails(**kwargs: str) -> FakeContext:
        if "libegl" not in kwargs:
            raise Exception("libEGL.so: cannot open shared object file")
        assert kwargs["libegl"] == "libEGL.so.1"
        return FakeContext()

    monkeypatch.setattr(moderngl, "create_standalone_context", first_fails)
    assert isinstance(create_egl_context(), FakeContext)


# ----------------------------------------------------------------------------- geometry
@pytest.mark.parametrize(
    "poly",
    [
        [(0, 0), (4, 0), (4, 1), (1, 1), (1, 3), (0, 3)],  # L
        [(0, 0), (3, 0), (3, 3), (2, 3), (2, 1), (1, 1), (1, 3), (0, 3)],  # U
        [(0, 0), (0, 3), (1, 3), (1, 1), (2, 1), (2, 3), (3, 3), (3, 0)],  # U, clockwise
        [(0, 0), (2, 0), (4, 0), (4, 2), (0, 2)],  # a collinear vertex
    ],
)
def test_triangulation_covers_non_convex_polygons(poly: list[tuple[float, float]]) -> None:
    tris = triangulate_polygon(poly)
    pts = np.asarray(poly, dtype=float)
    shape = Polygon(poly)
    t = pts[tris]  # (T, 3, 2)
    cross = (t[:, 1, 0] - t[:, 0, 0]) * (t[:, 2, 1] - t[:, 0, 1]) - (t[:, 1, 1] - t[:, 0, 1]) * (t[:, 2, 0] - t[:, 0, 0])
    assert np.all(cross > 0)  # counter-clockwise seen from +z
    assert abs(cross.sum() / 2 - shape.area) < 1e-9
    for tri in t:
        assert shape.buffer(1e-9).contains(Polygon(tri))


def test_object_geometry_stays_inside_its_box() -> None:
    for k, cat in enumerate(ALL_CATEGORIES):
        size = (0.5 + 0.3 * (k % 4), 0.6 + 0.25 * (k % 5), 0.4 + 0.3 * (k % 6))
        obj = HouseObject(k + 1, cat, (2.0, 3.0, size[2] / 2 + 0.1 * (k % 2)), size, 0.3 + 0.7 * k)
        b = MeshBuilder()
        add_object(b, obj, room_index=4)
        mesh = b.build()
        assert mesh.triangle_count >= 10, cat  # at least one box (its floor face skipped)
        p = mesh.vertices["pos"].astype(np.float64)
        c, s = math.cos(obj.yaw), math.sin(obj.yaw)
        d = p[:, :2] - np.array(obj.center[:2])
        local = np.column_stack([d @ np.array([c, s]), d @ np.array([-s, c]), p[:, 2] - obj.z_min])
        lim = np.array(size) / 2
        assert np.all(np.abs(local[:, :2]) <= lim[:2] + 1e-5), cat
        assert np.all((local[:, 2] >= -1e-5) & (local[:, 2] <= size[2] + 1e-5)), cat
        assert np.all(mesh.vertices["label"] == [SEMANTIC_ID[cat], k + 1, 4]), cat


def test_house_mesh_winding_matches_normals_and_labels() -> None:
    mesh = build_house_mesh(two_rooms())
    tri = mesh.vertices["pos"].reshape(-1, 3, 3).astype(np.float64)
    n = mesh.vertices["normal"].reshape(-1, 3, 3)[:, 0].astype(np.float64)
    face = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert np.all(np.einsum("ij,ij->i", face, n) > 0)  # CCW around the outward normal: safe to cull
    labels = mesh.vertices["label"]
    sems = set(labels[:, 0].tolist())
    for name in ("wall", "floor", "ceiling", "door_frame", "window", "bed", "chair"):
        assert SEMANTIC_ID[name] in sems, name
    # vertices come grouped by pattern, in draw order, covering the whole buffer
    covered = 0
    for pat, first, count in mesh.pattern_ranges:
        assert first == covered and np.all(mesh.vertices["pattern"][first:first + count] == pat)
        covered += count
    assert covered == len(mesh.vertices)
    assert [p for p, _, _ in mesh.pattern_ranges] == [p for p in meshes.DRAW_ORDER if p in set(mesh.vertices["pattern"])]
