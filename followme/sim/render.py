"""A vectorised pinhole RGB-D renderer for worlds made of vertical prisms, cylinders and spheres.

The camera is level (no roll, no pitch; position and yaw are free), like a RealSense mounted
horizontally on a mobile base. A pixel (u, v) then looks along ``s * (f + a_u r - b_v up)`` with
``a_u = (u - cx) / fx``, ``b_v = (v - cy) / fy``, f the forward and r the right axis, and ``s`` is
exactly the optical depth. Its horizontal direction depends on the column only and its height on
the row only, so a vertical prism (convex polygon, or an elliptic cylinder, extruded between two
heights) is intersected once per column in 2D, its height slab once per row, and the two combine by
an outer max / min into the exact 3D ray-prism entry depth (tops and bottoms included). Spheres
(heads, hands) are solved per pixel inside their small screen box. Every primitive only touches
its own screen rectangle, and a z-buffer keeps the nearest surface: depth and instance ids are
occlusion-correct.

Surfaces are shaded by the angle to the viewing ray and patterned (:mod:`followme.sim.scenario`
patterns: stripes, checks, a chest logo) in metric surface coordinates, so clothing looks the same
from any distance; the floor is a checkerboard. Output: RGB uint8, depth float32 in metres (0 where
nothing is within ``max_range``) and instance ids uint16 (0 = background and static world).
"""
import math
from dataclasses import dataclass
from typing import Tuple

import numpy as np

from followme.core.perception.camera import PinholeCamera
from followme.sim.scenario import Material

_HAIR = "hair"       # internal pattern of a head: color2 (hair) above the forehead and at the back


def d415(width=640, height=480) -> PinholeCamera:
    """A RealSense D415-like colour stream (fx = fy = 615 at 640x480: 55 x 43 deg) scaled to
    ``width`` x ``height``."""
    scale_x, scale_y = width / 640.0, height / 480.0
    return PinholeCamera(fx=615.0 * scale_x, fy=615.0 * scale_y, cx=(width - 1) / 2.0,
                         cy=(height - 1) / 2.0, width=int(width), height=int(height))


@dataclass(frozen=True)
class Prism:
    """A convex polygon (n x 2, counter-clockwise, map frame) extruded from ``z0`` to ``z1``."""

    polygon: np.ndarray
    z0: float
    z1: float
    material: Material
    instance: int = 0


@dataclass(frozen=True)
class Cylinder:
    """A vertical elliptic cylinder: semi-axes ``a`` along its ``yaw`` axis and ``b`` across it.

    Texture coordinates start at the front (the ``yaw`` direction), so a logo faces forward.
    """

    center: Tuple[float, float]
    yaw: float
    a: float
    b: float
    z0: float
    z1: float
    material: Material
    instance: int = 0


@dataclass(frozen=True)
class Sphere:
    """A sphere; ``yaw`` is its front (a head's face) for the hair pattern."""

    center: Tuple[float, float, float]
    radius: float
    material: Material
    yaw: float = 0.0
    instance: int = 0


@dataclass
class RenderedFrame:
    """One rendered view: rgb (H, W, 3) uint8, depth (H, W) float32 m (0 = none),
    instance (H, W) uint16."""

    rgb: np.ndarray
    depth: np.ndarray
    instance: np.ndarray


def pattern_mask(material, along, z, height):
    """True where ``material``'s second colour shows at surface coordinates (along, z) in metres.

    ``along`` runs horizontally from the surface's front, ``z`` up from its bottom, ``height`` is
    the surface's height (the logo sits at 70 % of it).
    """
    scale = material.scale
    if material.pattern == "hstripes":
        return np.floor(z / scale).astype(np.int64) % 2 == 1
    if material.pattern == "vstripes":
        return np.floor(along / scale).astype(np.int64) % 2 == 1
    if material.pattern == "checks":
        return (np.floor(z / scale).astype(np.int64)
                + np.floor(along / scale).astype(np.int64)) % 2 == 1
    if material.pattern == "logo":
        return (np.abs(along) < scale) & (np.abs(z - 0.7 * height) < scale)
    if material.pattern == _HAIR:       # along = angle from the face (rad), z = height above centre
        return (z > 0.3 * height) | (np.abs(along) > 1.9)
    return np.zeros(np.shape(z), dtype=bool)


def _shade(material, mask, light):
    colors = np.where(mask[:, None], np.asarray(material.color2, np.float32),
                      np.asarray(material.color, np.float32))
    return np.clip(colors * light[:, None], 0, 255).astype(np.uint8)


class Renderer:
    """Renders primitives seen from a level pinhole camera into RGB, depth and instance ids."""

    def __init__(self, intrinsics, max_range=10.0, near=0.05,
                 background=(188, 196, 206), floor_colors=((150, 150, 145), (120, 118, 112)),
                 floor_tile=0.5):
        if not isinstance(intrinsics, PinholeCamera):
            raise ValueError(f"intrinsics must be a PinholeCamera, got {intrinsics!r}")
        if not math.isfinite(max_range) or max_range <= near:
            raise ValueError(f"max_range must be a finite distance > near ({near}), "
                             f"got {max_range!r}")
        if not near > 0:
            raise ValueError(f"near must be > 0, got {near!r}")
        if not floor_tile > 0:
            raise ValueError(f"floor_tile must be > 0, got {floor_tile!r}")
        self.intrinsics = intrinsics
        self.max_range, self.near, self.floor_tile = (float(max_range), float(near),
                                                      float(floor_tile))
        self.background = np.asarray(background, np.uint8)
        self.floor_colors = np.asarray(floor_colors, np.float32)
        self.a_u = ((np.arange(intrinsics.width) - intrinsics.cx)
                    / intrinsics.fx).astype(np.float64)
        # skip primitives whose bounding circle is outside the view (same image)
        self.cull = True
        self.b_v = ((np.arange(intrinsics.height) - intrinsics.cy)
                    / intrinsics.fy).astype(np.float64)

    # -- camera ----------------------------------------------------------------------------------
    @staticmethod
    def _axes(pose):
        x, y, z, yaw = pose
        forward = np.array([math.cos(yaw), math.sin(yaw)])
        right = np.array([math.sin(yaw), -math.cos(yaw)])
        return np.array([x, y], np.float64), float(z), forward, right

    def project(self, camera_pose, point):
        """(u, v, depth) of a map-frame 3D point seen from ``camera_pose`` (x, y, z, yaw);
        None if behind."""
        origin, cam_z, forward, right = self._axes(camera_pose)
        rel = np.asarray(point[:2], np.float64) - origin
        depth = float(rel @ forward)
        if depth <= self.near:
            return None
        k = self.intrinsics
        return (k.cx + k.fx * float(rel @ right) / depth, k.cy + k.fy * (cam_z - point[2]) / depth,
                depth)

    # -- rendering -------------------------------------------------------------------------------
    def render(self, camera_pose, primitives):
        """A :class:`RenderedFrame` of ``primitives`` seen from ``camera_pose`` = (x, y, z, yaw)."""
        k = self.intrinsics
        origin, cam_z, forward, right = self._axes(camera_pose)
        if cam_z <= 0:
            raise ValueError(f"camera_pose: the camera must be above the floor, z = {cam_z!r}")
        # Horizontal ray direction of every column (per unit of optical depth).
        dirs = forward[None, :] + self.a_u[:, None] * right[None, :]
        depth = np.full((k.height, k.width), np.inf, np.float64)
        rgb = np.empty((k.height, k.width, 3), np.uint8)
        rgb[:] = self.background
        instance = np.zeros((k.height, k.width), np.uint16)
        self._floor(origin, cam_z, dirs, depth, rgb)
        for primitive in primitives:
            if self.cull and not self._may_be_seen(primitive, origin, forward, right):
                continue
            if isinstance(primitive, Sphere):
                self._sphere(primitive, origin, cam_z, dirs, depth, rgb, instance)
            elif isinstance(primitive, (Prism, Cylinder)):
                self._prism(primitive, origin, cam_z, dirs, depth, rgb, instance)
            else:
                raise ValueError(f"primitives: unknown primitive {primitive!r}")
        depth[~(depth <= self.max_range)] = 0.0  # out of range: colour, but no depth (like a D415)
        return RenderedFrame(rgb, depth.astype(np.float32), instance)

    def _may_be_seen(self, primitive, origin, forward, right):
        """False when the primitive's bounding circle (floor plane) lies wholly behind the near
        plane or beside the horizontal field of view: no column's ray can reach it."""
        if isinstance(primitive, Prism):
            poly = np.asarray(primitive.polygon, np.float64)
            centre = poly.mean(axis=0)
            radius = float(np.sqrt(((poly - centre) ** 2).sum(axis=1).max()))
        elif isinstance(primitive, Cylinder):
            centre, radius = np.asarray(primitive.center, np.float64), max(primitive.a, primitive.b)
        elif isinstance(primitive, Sphere):
            centre, radius = np.asarray(primitive.center[:2], np.float64), primitive.radius
        else:
            return True
        rel = centre - origin
        d, lateral = float(rel @ forward), float(rel @ right)
        if d + radius <= self.near:
            return False
        a_lo, a_hi = float(self.a_u[0]), float(self.a_u[-1])
        margin = radius * 1.001 + 1e-6
        return ((lateral - a_hi * d) <= margin * math.hypot(1.0, a_hi)
                and (a_lo * d - lateral) <= margin * math.hypot(1.0, a_lo))

    def _floor(self, origin, cam_z, dirs, depth, rgb):
        rows = np.nonzero(self.b_v > 0)[0]
        if rows.size == 0:
            return
        s = cam_z / self.b_v[rows]                          # depth of the floor, per row
        px = origin[0] + s[:, None] * dirs[None, :, 0]
        py = origin[1] + s[:, None] * dirs[None, :, 1]
        tile = (np.floor(px / self.floor_tile).astype(np.int64)
                + np.floor(py / self.floor_tile).astype(np.int64)) % 2
        fade = np.clip(1.1 - 0.04 * s, 0.6, 1.0)[:, None, None]
        rgb[rows] = np.clip(self.floor_colors[tile] * fade, 0, 255).astype(np.uint8)
        depth[rows] = s[:, None]

    def _zslab(self, cam_z, z0, z1):
        """Per row, the depth interval [lo, hi] in which the ray's height is within [z0, z1]."""
        b = self.b_v
        with np.errstate(divide="ignore", invalid="ignore"):
            t0, t1 = (cam_z - z1) / b, (cam_z - z0) / b
        lo, hi = np.minimum(t0, t1), np.maximum(t0, t1)
        level = b == 0
        inside = z0 <= cam_z <= z1
        lo[level] = -np.inf if inside else np.inf
        hi[level] = np.inf if inside else -np.inf
        return lo, hi

    def _columns(self, primitive, origin, dirs):
        """Per column: entry and exit depth, texture coordinate along the surface
        and light factor."""
        if isinstance(primitive, Cylinder):
            c, s = math.cos(primitive.yaw), math.sin(primitive.yaw)
            rot = np.array([[c, s], [-s, c]])                 # map -> cylinder frame
            p = rot @ (origin - np.asarray(primitive.center, np.float64))
            q = dirs @ rot.T
            P = p / (primitive.a, primitive.b)
            Q = q / (primitive.a, primitive.b)
            A = np.einsum("ij,ij->i", Q, Q)
            B = 2.0 * (Q @ P)
            C = P @ P - 1.0
            disc = B * B - 4.0 * A * C
            root = np.sqrt(np.maximum(disc, 0.0))
            s_in = np.where(disc > 0, (-B - root) / (2 * A), np.inf)
            s_out = np.where(disc > 0, (-B + root) / (2 * A), -np.inf)
            hit = p[None, :] + np.where(np.isfinite(s_in), s_in, 0.0)[:, None] * q
            theta = np.arctan2(hit[:, 1] / primitive.b, hit[:, 0] / primitive.a)
            along = theta * 0.5 * (primitive.a + primitive.b)
            normal = hit / (primitive.a ** 2, primitive.b ** 2)
        else:
            poly = np.asarray(primitive.polygon, np.float64)
            edges = np.roll(poly, -1, axis=0) - poly
            normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)          # outward for CCW
            normals /= np.linalg.norm(normals, axis=1, keepdims=True)
            num = np.einsum("ij,ij->i", poly - origin, normals)               # (edges,)
            den = dirs @ normals.T                                             # (cols, edges)
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = num[None, :] / den
            entering, leaving = den < 0, den > 0
            enter = np.where(entering, ratio, -np.inf)
            s_in = enter.max(axis=1)
            s_out = np.where(leaving, ratio, np.inf).min(axis=1)
            never = ((den == 0) & (num[None, :] < 0)).any(axis=1)
            s_in = np.where(never | (s_in > s_out), np.inf, s_in)
            s_out = np.where(never, -np.inf, s_out)
            edge = enter.argmax(axis=1)
            hit = origin[None, :] + np.where(np.isfinite(s_in), s_in, 0.0)[:, None] * dirs
            tangent = edges[edge] / np.linalg.norm(edges[edge], axis=1, keepdims=True)
            along = np.einsum("ij,ij->i", hit - poly[edge], tangent)
            normal = normals[edge]
        light = 0.35 + 0.65 * np.abs(np.einsum("ij,ij->i", normal, dirs)) / (
            np.linalg.norm(normal, axis=1) * np.linalg.norm(dirs, axis=1) + 1e-12)
        return s_in, s_out, along, light

    def _screen_box(self, s_in, s_out, lo, hi):
        cols = np.nonzero((s_out > self.near) & (s_in <= s_out))[0]
        if cols.size == 0:
            return None
        u0, u1 = cols[0], cols[-1] + 1
        s_min = max(float(np.min(s_in[u0:u1])), self.near)
        s_max = float(np.max(s_out[u0:u1]))
        rows = np.nonzero(np.maximum(lo, s_min) <= np.minimum(hi, s_max))[0]
        if rows.size == 0:
            return None
        return rows[0], rows[-1] + 1, u0, u1

    def _prism(self, prim, origin, cam_z, dirs, depth, rgb, instance):
        s_in, s_out, along, light = self._columns(prim, origin, dirs)
        lo, hi = self._zslab(cam_z, prim.z0, prim.z1)
        box = self._screen_box(s_in, s_out, lo, hi)
        if box is None:
            return
        v0, v1, u0, u1 = box
        enter = np.maximum(s_in[None, u0:u1], lo[v0:v1, None])
        exit_ = np.minimum(s_out[None, u0:u1], hi[v0:v1, None])
        hit = (enter <= exit_) & (enter > self.near) & (enter < depth[v0:v1, u0:u1])
        iv, iu = np.nonzero(hit)
        if iv.size == 0:
            return
        rows, cols = iv + v0, iu + u0
        s = enter[iv, iu]
        z = cam_z - s * self.b_v[rows] - prim.z0
        cap = lo[rows] > s_in[cols]                     # entered through the top or bottom face
        mask = pattern_mask(prim.material, along[cols], z, prim.z1 - prim.z0) & ~cap
        shade = np.where(cap, 0.85, light[cols])
        depth[rows, cols] = s
        rgb[rows, cols] = _shade(prim.material, mask, shade)
        instance[rows, cols] = prim.instance

    def _sphere(self, prim, origin, cam_z, dirs, depth, rgb, instance):
        cx, cy, cz = prim.center
        r = prim.radius
        rel = origin - (cx, cy)
        # Columns whose vertical ray plane can meet the sphere: the horizontal disc test.
        A2 = np.einsum("ij,ij->i", dirs, dirs)
        B2 = 2.0 * (dirs @ rel)
        disc2 = B2 * B2 - 4.0 * A2 * (rel @ rel - r * r)
        s_in = np.where(disc2 > 0, (-B2 - np.sqrt(np.maximum(disc2, 0))) / (2 * A2), np.inf)
        s_out = np.where(disc2 > 0, (-B2 + np.sqrt(np.maximum(disc2, 0))) / (2 * A2), -np.inf)
        lo, hi = self._zslab(cam_z, cz - r, cz + r)
        box = self._screen_box(s_in, s_out, lo, hi)
        if box is None:
            return
        v0, v1, u0, u1 = box
        dx, dy = dirs[u0:u1, 0][None, :], dirs[u0:u1, 1][None, :]
        dz = -self.b_v[v0:v1, None]
        mz = cam_z - cz
        A = dx * dx + dy * dy + dz * dz
        B = 2.0 * (dx * rel[0] + dy * rel[1] + dz * mz)
        C = rel @ rel + mz * mz - r * r
        disc = B * B - 4.0 * A * C
        s = (-B - np.sqrt(np.maximum(disc, 0.0))) / (2.0 * A)
        hit = (disc > 0) & (s > self.near) & (s < depth[v0:v1, u0:u1])
        iv, iu = np.nonzero(hit)
        if iv.size == 0:
            return
        s = s[iv, iu]
        rows, cols = iv + v0, iu + u0
        px = origin[0] + s * dirs[cols, 0] - cx
        py = origin[1] + s * dirs[cols, 1] - cy
        pz = cam_z - s * self.b_v[rows] - cz
        angle = np.arctan2(py, px) - prim.yaw
        angle = (angle + np.pi) % (2 * np.pi) - np.pi
        mask = pattern_mask(prim.material, angle, pz, r)
        view = np.stack([dirs[cols, 0], dirs[cols, 1], -self.b_v[rows]], axis=1)
        light = 0.35 + 0.65 * np.abs(px * view[:, 0] + py * view[:, 1] + pz * view[:, 2]) / (
            r * np.linalg.norm(view, axis=1))
        depth[rows, cols] = s
        rgb[rows, cols] = _shade(prim.material, mask, light)
        instance[rows, cols] = prim.instance


def head_material(skin, hair):
    """The material of a head: skin in front, ``hair`` on top and at the back."""
    return Material(tuple(skin), _HAIR, tuple(hair), 1.0)
