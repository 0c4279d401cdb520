"""Headless OpenGL renderer of a :class:`~semnav.sim.house.House` (moderngl over EGL).

One pass into five render targets, no multisampling, so labels are exact:

* colour, RGBA8: Lambert + ambient shading with per-face normals, cheap procedural patterns
  (wood planks, tiles, carpet, baseboards) computed from world coordinates;
* metric z-depth, R32F: distance along the optical axis in metres (``1 / gl_FragCoord.w``);
* semantic id, instance id, room index: three R32I targets holding label + 1 (cleared to 0, so
  "nothing" reads back as -1).

The static house is one VBO built once per house, grouped by surface pattern and drawn with one
call per pattern present (at most eight; each pattern has its own specialised shader). The camera is a pinhole
at ``camera.height_m`` above the floor looking horizontally along the pose's yaw (pitch 0),
``fx = fy`` from ``camera.hfov``, principal point at the image centre. Images use the numpy
convention: row 0 is the top, column 0 the left.

Example (needs EGL)::

    with Renderer(house, CameraSpec()) as r:
        frame = r.render(Pose2D(1.0, 2.0, 0.0))
        frame.depth[240, 320]  # metres along the optical axis
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass
from types import TracebackType
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from semnav.datatypes import CameraSpec, LabelFrames, Pose2D
from semnav.errors import ConfigError, RendererUnavailable
from semnav.sim.house import House
from semnav.sim.meshes import DRAW_ORDER, VERTEX_ATTRIBUTES, HouseMesh, build_house_mesh

if TYPE_CHECKING:
    import moderngl

log = logging.getLogger(__name__)

EGL_HINT = (
    "no headless OpenGL context could be created over EGL: the EGL library and a Mesa OpenGL driver "
    "(llvmpipe works on a CPU) are needed; install them, e.g. `apt install libegl1 libgl1-mesa-dri`"
)


@dataclass(frozen=True)
class RenderConfig:
    """Renderer settings.

    Attributes:
        ceiling: draw a ceiling over every room at its wall height.
        light_dir: (3,) direction towards the main light, world frame (normalised internally).
        fill_dir: (3,) direction towards a weaker fill light, world frame.
        ambient: ambient light factor.
        diffuse: main light Lambert factor.
        fill: fill light Lambert factor.
        bounce: light from below on downward faces (ceilings), times -normal_z.
        distance_attenuation: colour is divided by (1 + k * z-depth), k in 1/metres.
        background: RGB uint8 where nothing is hit (e.g. through a window).
        near: near clipping plane in metres.
        far: far clipping plane in metres.
    """

    ceiling: bool = True
    light_dir: tuple[float, float, float] = (0.35, 0.55, 0.76)
    fill_dir: tuple[float, float, float] = (-0.6, -0.25, 0.35)
    ambient: float = 0.58
    diffuse: float = 0.42
    fill: float = 0.22
    bounce: float = 0.3
    distance_attenuation: float = 0.035
    background: tuple[int, int, int] = (186, 212, 236)
    near: float = 0.05
    far: float = 100.0

    def __post_init__(self) -> None:
        if not 0.0 < self.near < self.far:
            raise ConfigError(f"RenderConfig: need 0 < near < far, got near={self.near}, far={self.far}")
        for name, v in (("light_dir", self.light_dir), ("fill_dir", self.fill_dir)):
            if len(v) != 3 or float(np.linalg.norm(v)) == 0.0:
                raise ConfigError(f"RenderConfig.{name}: need a non-zero 3-vector, got {v}")
        if len(self.background) != 3 or not all(0 <= c <= 255 for c in self.background):
            raise ConfigError(f"RenderConfig.background: need 3 ints in 0..255, got {self.background}")
        if min(self.ambient, self.diffuse, self.fill, self.bounce, self.distance_attenuation) < 0:
            raise ConfigError("RenderConfig: lighting factors must be >= 0")


@dataclass(frozen=True, eq=False)
class RenderedFrame:
    """One rendered view; every array is (H, W), row 0 the top of the image.

    Attributes:
        rgb: (H, W, 3) uint8 colour.
        depth: (H, W) float32 metric z-depth in metres (along the optical axis), np.inf where
            nothing was hit.
        semantic: (H, W) int32 semantic id (:data:`semnav.categories.SEMANTIC_ID`), -1 nothing.
        instance: (H, W) int32 object instance id, 0 structure, -1 nothing.
        room: (H, W) int32 index into ``house.rooms`` of the room the surface belongs to, -1 none.
    """

    rgb: NDArray[np.uint8]
    depth: NDArray[np.float32]
    semantic: NDArray[np.int32]
    instance: NDArray[np.int32]
    room: NDArray[np.int32]

    def label_frames(self, room_types: tuple[str, ...]) -> LabelFrames:
        """The label part as :class:`~semnav.datatypes.LabelFrames` (``room_types`` per room index)."""
        return LabelFrames(self.semantic, self.instance, self.room, room_types, self.depth)


_VERTEX_SHADER = """
#version 330
#define PATTERN %(pattern)d
uniform mat4 u_view;
uniform mat4 u_proj;
uniform vec3 u_light;
uniform vec3 u_fill_dir;
uniform float u_ambient;
uniform float u_diffuse;
uniform float u_fill;
uniform float u_bounce;
in vec3 in_pos;
in vec3 in_normal;
in vec3 in_color;
in ivec3 in_label;
out vec3 v_world;
flat out vec3 v_color;
flat out float v_shade;
flat out ivec3 v_label;
void main() {
    v_world = in_pos;
    v_color = in_color;
    v_label = in_label + 1;  // 0 is the cleared "nothing"
#if PATTERN == 6
    v_shade = 1.0;  // unlit (lamp shade)
#else
    // Lambert + ambient per face (flat normals): main light, fill light, bounce onto downward faces
    vec3 n = in_normal;
    v_shade = u_ambient + u_diffuse * max(dot(n, u_light), 0.0) + u_fill * max(dot(n, u_fill_dir), 0.0)
            + u_bounce * max(-n.z, 0.0);
#endif
    gl_Position = u_proj * (u_view * vec4(in_pos, 1.0));
}
"""

# One program per pattern (``#define PATTERN n``): llvmpipe runs both sides of a branch, so a
# single uber-shader would pay for every pattern on every pixel.
_FRAGMENT_SHADER = """
#version 330
#define PATTERN %(pattern)d
uniform float u_atten;
in vec3 v_world;
flat in vec3 v_color;
flat in float v_shade;
flat in ivec3 v_label;
layout(location = 0) out vec4 f_color;
layout(location = 1) out float f_depth;
layout(location = 2) out int f_semantic;
layout(location = 3) out int f_instance;
layout(location = 4) out int f_room;

uint hash1(uint x) {
    x ^= x >> 16; x *= 0x7feb352du; x ^= x >> 15; x *= 0x846ca68bu; x ^= x >> 16;
    return x;
}
float hash2(ivec2 c) {
    return float(hash1(uint(c.x) * 1973u ^ hash1(uint(c.y) + 0x9e3779b9u))) * (1.0 / 4294967295.0);
}
// 1 on grid lines of the given period and width (metres), faded out when lines get sub-pixel.
float grid_lines(vec2 p, vec2 period, float width, vec2 fw) {
    vec2 f = fract(p / period) * period;
    vec2 d = min(f, period - f);
    vec2 aa = max(fw, vec2(1e-5));
    vec2 m = 1.0 - smoothstep(vec2(width * 0.5) - aa * 0.5, vec2(width * 0.5) + aa * 0.5, d);
    vec2 vis = clamp(1.0 - (fw / period - 0.15) * 4.0, 0.0, 1.0);
    return max(m.x * vis.x, m.y * vis.y);
}

void main() {
    vec3 albedo = v_color;
#if PATTERN == 1
    // wood planks along x, random tone per plank, dark seams
    vec2 fw = fwidth(v_world.xy);
    float pw = 0.16;
    float row = floor(v_world.y / pw);
    float plen = 1.3;
    float off = hash2(ivec2(int(row), 7)) * plen;
    float col = floor((v_world.x + off) / plen);
    float tone = 0.80 + 0.36 * hash2(ivec2(int(row), int(col)));
    float grain = 0.05 * sin(v_world.y * 90.0 + 3.0 * sin(v_world.x * 2.3 + row)) * clamp(1.0 - fw.y * 60.0, 0.0, 1.0);
    float seam = max(grid_lines(vec2(0.0, v_world.y), vec2(1.0, pw), 0.007, fw),
                     grid_lines(vec2(v_world.x + off, 0.0), vec2(plen, 1.0), 0.007, fw));
    albedo = mix(v_color * (tone + grain), v_color * 0.4, seam);
#elif PATTERN == 2 || PATTERN == 5
    // square tiles (2: 0.30 m) or a two-tone checkerboard (5: 0.40 m), light grout
    vec2 fw = fwidth(v_world.xy);
    float ts = (PATTERN == 2) ? 0.30 : 0.40;
    ivec2 cell = ivec2(floor(v_world.xy / ts));
    float tone = 0.95 + 0.07 * hash2(cell);
#if PATTERN == 5
    if (((cell.x + cell.y) & 1) == 1) tone *= 0.62;
#endif
    float g = grid_lines(v_world.xy, vec2(ts), 0.008, fw);
    albedo = mix(v_color * tone, vec3(0.62, 0.62, 0.60), g);
#elif PATTERN == 3
    // carpet: fine noise (faded with distance) and a faint mottle
    vec2 fw = fwidth(v_world.xy);
    float fine = hash2(ivec2(floor(v_world.xy / 0.012 + 1000.0))) - 0.5;
    float mottle = hash2(ivec2(floor(v_world.xy / 0.25 + 1000.0))) - 0.5;
    float amp = clamp(1.0 - max(fw.x, fw.y) / 0.012, 0.0, 1.0);
    albedo = v_color * (1.0 + 0.10 * fine * amp + 0.05 * mottle);
#elif PATTERN == 4
    // painted wall with a white baseboard and a slightly darker lower wall
    if (v_world.z < 0.08) {
        albedo = vec3(0.95, 0.94, 0.91);
    } else if (v_world.z < 0.09) {
        albedo = vec3(0.78, 0.77, 0.74);
    }
    albedo *= 1.0 - 0.06 * clamp(0.6 - v_world.z, 0.0, 0.6);
#elif PATTERN == 7
    // screen: faint diagonal sheen
    float s = fract((v_world.x + v_world.y) * 0.7 + v_world.z * 1.1);
    albedo = v_color + vec3(0.05, 0.06, 0.08) * smoothstep(0.4, 0.6, s) * (1.0 - smoothstep(0.6, 0.8, s));
#endif
    float z = 1.0 / gl_FragCoord.w;  // metric z-depth (eye-space distance along the optical axis)
    f_color = vec4(clamp(albedo * (v_shade / (1.0 + u_atten * z)), 0.0, 1.0), 1.0);
    f_depth = z;
    f_semantic = v_label.x;
    f_instance = v_label.y;
    f_room = v_label.z;
}
"""

_ATTRIBUTE_BYTES = {"in_pos": ("3f", 12), "in_normal": ("3f", 12), "in_color": ("3f", 12), "in_pattern": ("1i", 4),
                    "in_label": ("3i", 12)}


def _vertex_format(prog: Any) -> tuple[str, ...]:
    """The VBO layout for ``prog`` as (format, *attribute names); attributes it dropped become padding."""
    fmt: list[str] = []
    names: list[str] = []
    for name in VERTEX_ATTRIBUTES:
        f, nbytes = _ATTRIBUTE_BYTES[name]
        if name in prog:
            fmt.append(f)
            names.append(name)
        else:
            fmt.append(f"{nbytes}x")
    return (" ".join(fmt), *names)


def create_egl_context() -> moderngl.Context:
    """A headless moderngl context over EGL, OpenGL 3.3 or newer.

    Tries the default ``libEGL.so`` first, then ``libEGL.so.1`` (distributions that ship only the
    versioned library).

    Raises:
        RendererUnavailable: no context could be made; the message says what to install.
    """
    try:
        import moderngl
    except ImportError as e:  # moderngl is a core dependency; say so clearly anyway
        raise RendererUnavailable(f"the renderer needs moderngl (pip install moderngl): {e}") from e
    tried: list[str] = []
    attempts: list[dict[str, Any]] = [{"backend": "egl"}, {"backend": "egl", "libegl": "libEGL.so.1"}]
    for kwargs in attempts:
        try:
            ctx = moderngl.create_standalone_context(**kwargs)
        except Exception as e:  # glcontext raises plain Exceptions for a missing library or display
            tried.append(f"{kwargs.get('libegl', 'libEGL.so')}: {e}")
            continue
        if ctx.version_code < 330:
            tried.append(f"OpenGL {ctx.version_code} < 3.3")
            ctx.release()
            continue
        return ctx
    raise RendererUnavailable(f"{EGL_HINT} (tried {'; '.join(tried)})")


def _projection(camera: CameraSpec, near: float, far: float) -> NDArray[np.float64]:
    """(4, 4) OpenGL projection from the pinhole intrinsics, rows flipped so row 0 reads as the top.

    Eye frame: x right, y up, looking along -z. A point projects to pixel column
    ``u = cx + fx * x / -z`` and row (from the top) ``v = cy - fy * y / -z``.
    """
    w, h = camera.width, camera.height
    fx, fy, cx, cy = camera.fx, camera.fy, camera.cx, camera.cy
    p = np.zeros((4, 4))
    p[0, 0] = 2 * fx / w
    p[0, 2] = 1 - 2 * cx / w
    p[1, 1] = -2 * fy / h  # flipped: GL's first framebuffer row becomes image row 0 (top)
    p[1, 2] = 2 * cy / h - 1
    p[2, 2] = -(far + near) / (far - near)
    p[2, 3] = -2 * far * near / (far - near)
    p[3, 2] = -1.0
    return p


def view_matrix(pose: Pose2D, height_m: float) -> NDArray[np.float64]:
    """(4, 4) world -> OpenGL eye transform for a camera at (x, y, height_m) looking along yaw.

    Eye x = right of the heading, eye y = world up, eye -z = the heading (pitch 0).
    """
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    right = np.array([s, -c, 0.0])
    up = np.array([0.0, 0.0, 1.0])
    back = np.array([-c, -s, 0.0])
    eye = np.array([pose.x, pose.y, height_m])
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = right, up, back
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def _mat_bytes(m: NDArray[np.float64]) -> bytes:
    return np.ascontiguousarray(m.T, dtype=np.float32).tobytes()  # GLSL wants column-major


class Renderer:
    """Renders RGB, metric z-depth and label frames of a house from world-frame poses.

    Args:
        house: the house to draw (its geometry is uploaded once; see :meth:`load_house`).
        camera: pinhole camera spec (size in pixels, hfov in radians, height in metres).
        config: shading and clipping settings.

    Raises:
        RendererUnavailable: no EGL/OpenGL 3.3 context could be created.
    """

    def __init__(self, house: House, camera: CameraSpec, config: RenderConfig = RenderConfig()) -> None:
        self.camera = camera
        self.config = config
        self._ctx: Any = create_egl_context()
        self._house: House | None = None
        self._mesh: HouseMesh | None = None
        self._vbo: Any = None
        self._draws: list[tuple[Any, int, int]] = []  # (vertex array, first vertex, count) per pattern
        # GL objects made by _setup; declared here so that close() after a failed set-up finds them all
        self._progs: dict[int, Any] = {}
        self._labels: list[Any] = []
        self._fbo: Any = None
        self._fbo_color: Any = None
        self._fbo_depth: Any = None
        self._fbo_label: Any = None
        self._color: Any = None
        self._depth: Any = None
        self._zbuf: Any = None
        try:
            with self._ctx:
                self._setup()
            self.load_house(house)
        except Exception:
            self.close()
            raise

    # ----------------------------------------------------------------- set-up
    def _setup(self) -> None:
        import moderngl

        ctx, cam, cfg = self._ctx, self.camera, self.config
        size = (cam.width, cam.height)
        self._progs = {pat: ctx.program(vertex_shader=_VERTEX_SHADER % {"pattern": pat},
                                        fragment_shader=_FRAGMENT_SHADER % {"pattern": pat})
                       for pat in DRAW_ORDER}
        self._color = ctx.renderbuffer(size, components=4, dtype="f1")
        self._depth = ctx.renderbuffer(size, components=1, dtype="f4")
        self._labels = [ctx.renderbuffer(size, components=1, dtype="i4") for _ in range(3)]
        self._zbuf = ctx.depth_renderbuffer(size)
        self._fbo = ctx.framebuffer(color_attachments=[self._color, self._depth, *self._labels], depth_attachment=self._zbuf)
        # clearing targets on their own framebuffers gives each its own clear value
        self._fbo_color = ctx.framebuffer(color_attachments=[self._color])
        self._fbo_depth = ctx.framebuffer(color_attachments=[self._depth])
        self._fbo_label = ctx.framebuffer(color_attachments=self._labels, depth_attachment=self._zbuf)
        self._bg = tuple(c / 255.0 for c in cfg.background)
        self._bg_u8 = np.array(cfg.background, dtype=np.uint8)
        light = np.asarray(cfg.light_dir, float)
        fill = np.asarray(cfg.fill_dir, float)
        self._set("u_proj", _mat_bytes(_projection(cam, cfg.near, cfg.far)))
        self._set("u_light", tuple(light / np.linalg.norm(light)))
        self._set("u_fill_dir", tuple(fill / np.linalg.norm(fill)))
        self._set("u_ambient", cfg.ambient)
        self._set("u_diffuse", cfg.diffuse)
        self._set("u_fill", cfg.fill)
        self._set("u_bounce", cfg.bounce)
        self._set("u_atten", cfg.distance_attenuation)
        ctx.enable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        ctx.disable(moderngl.BLEND)
        ctx.cull_face = "back"
        ctx.front_face = "cw"  # the flipped projection mirrors the winding in window space

    def _set(self, name: str, value: Any) -> None:
        """Set a uniform in every program (bytes are written raw); uniforms a compiler removed are skipped."""
        for prog in self._progs.values():
            if name not in prog:
                continue
            if isinstance(value, bytes):
                prog[name].write(value)
            else:
                prog[name].value = value

    @property
    def house(self) -> House:
        """The house currently loaded."""
        if self._house is None:
            raise RendererUnavailable("renderer is closed")
        return self._house

    @property
    def mesh(self) -> HouseMesh:
        """The geometry of the current house (for inspection and tests)."""
        if self._mesh is None:
            raise RendererUnavailable("renderer is closed")
        return self._mesh

    def load_house(self, house: House) -> None:
        """Replace the drawn house, re-using the GL context, shaders and framebuffers."""
        if self._ctx is None:
            raise RendererUnavailable("renderer is closed")
        t0 = time.perf_counter()
        mesh = build_house_mesh(house, ceiling=self.config.ceiling)
        with self._ctx:  # make our context current (several renderers may live in one process)
            self._release_geometry()
            if len(mesh.vertices):
                self._vbo = self._ctx.buffer(mesh.vertices.tobytes())
                for pat, first, count in mesh.pattern_ranges:
                    prog = self._progs[pat]
                    vao = self._ctx.vertex_array(prog, [(self._vbo, *_vertex_format(prog))])
                    self._draws.append((vao, first, count))
        self._house, self._mesh = house, mesh
        log.debug("house %s: %d triangles in %d draw calls, built in %.1f ms", house.id, mesh.triangle_count,
                  len(self._draws), 1e3 * (time.perf_counter() - t0))

    # ----------------------------------------------------------------- render
    def render(self, pose: Pose2D) -> RenderedFrame:
        """Render the view from a world-frame pose.

        Args:
            pose: camera position (x, y) in metres on the floor plan and yaw in radians CCW from
                +x, world frame; the camera is ``camera.height_m`` above the floor, pitch 0.

        Returns:
            A :class:`RenderedFrame` of freshly allocated arrays.
        """
        if self._ctx is None or self._mesh is None:
            raise RendererUnavailable("renderer is closed")
        with self._ctx:  # make our context current (several renderers may live in one process)
            return self._render(pose)

    def _render(self, pose: Pose2D) -> RenderedFrame:
        cam = self.camera
        self._set("u_view", _mat_bytes(view_matrix(pose, cam.height_m)))
        self._fbo_color.clear(*self._bg, 1.0)
        self._fbo_depth.clear(math.inf, 0.0, 0.0, 0.0)
        self._fbo_label.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)  # float 0.0 has the bits of int 0
        self._fbo.use()
        for vao, first, count in self._draws:
            vao.render(first=first, vertices=count)
        h, w = cam.height, cam.width
        rgb = np.empty((h, w, 3), dtype=np.uint8)
        depth = np.empty((h, w), dtype=np.float32)
        self._fbo.read_into(rgb, components=3, attachment=0, dtype="f1")
        self._fbo.read_into(depth, components=1, attachment=1, dtype="f4")
        labels = []
        for k in range(3):
            lab = np.empty((h, w), dtype=np.int32)
            self._fbo.read_into(lab, components=1, attachment=2 + k, dtype="i4")
            np.subtract(lab, 1, out=lab)  # stored as label + 1
            labels.append(lab)
        return RenderedFrame(rgb=rgb, depth=depth, semantic=labels[0], instance=labels[1], room=labels[2])

    # ----------------------------------------------------------------- life cycle
    def _release_geometry(self) -> None:
        for vao, _, _ in self._draws:
            vao.release()
        self._draws = []
        if self._vbo is not None:
            self._vbo.release()
            self._vbo = None

    def close(self) -> None:
        """Release every GL object and the context (idempotent)."""
        if self._ctx is None:
            return
        with self._ctx:
            self._release_geometry()
            for prog in self._progs.values():
                prog.release()
            self._progs = {}
            for obj in (self._fbo, self._fbo_color, self._fbo_depth, self._fbo_label, self._color, self._depth,
                        self._zbuf):
                if obj is not None:
                    obj.release()
            self._fbo = self._fbo_color = self._fbo_depth = self._fbo_label = None
            self._color = self._depth = self._zbuf = None
            for rb in self._labels:
                rb.release()
            self._labels = []
        self._ctx.release()
        self._ctx = None
        self._mesh = None
        self._house = None

    def __enter__(self) -> Renderer:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # interpreter shutdown: GL may already be gone
            pass


def benchmark_poses(house: House, count: int) -> list[Pose2D]:
    """``count`` deterministic world-frame poses: each room's interior point, yaw in 30 degree steps."""
    pts = [house.room_shapes()[r.id].representative_point() for r in house.rooms]
    return [Pose2D(pts[i % len(pts)].x, pts[i % len(pts)].y, math.radians(30.0 * (i // len(pts) + i))) for i in range(count)]


def bench_render(house: House, camera: CameraSpec, frames: int = 200, config: RenderConfig = RenderConfig(),
                 poses: list[Pose2D] | None = None) -> float:
    """Frames per second of :meth:`Renderer.render` (RGB + depth + labels, readback included).

    Args:
        house: the house to render.
        camera: camera spec (its width/height set the resolution).
        frames: number of timed frames (after 5 warm-up frames).
        config: renderer settings.
        poses: world poses to render (default :func:`benchmark_poses`); ``frames`` of them are timed.

    Returns:
        Rendered frames per second (wall clock).
    """
    with Renderer(house, camera, config) as r:
        poses = benchmark_poses(house, frames) if poses is None else list(poses)[:frames]
        frames = len(poses)
        for p in poses[:5]:
            r.render(p)
        t0 = time.perf_counter()
        for p in poses:
            r.render(p)
        return frames / (time.perf_counter() - t0)
