"""Offscreen 3D pictures of the turnout and the wheelsets from the model's own geometry.

Two layers, kept apart:

* **Geometry** (numpy in, numpy out): :func:`track_scene` builds the rails as solids extruded along their rail lines
  from the sections the contact uses (:meth:`contact.turnout_sections.TurnoutSections.placement`: stock rails,
  planed switch blades, closure and wing rails, crossing nose), the check rails and the sleepers as boxes at the FE
  model's positions and lengths, and draws the rails and sleepers displaced by a modal state q (u = Φ q at the FE
  nodes). :func:`wheelset_mesh` is a wheelset as solids of revolution of a wheel profile with its axle.
  :func:`camera_preset` and :func:`project` are the camera as numbers, so that a test can find where a point of the
  scene lands in the picture.
* **Rendering**: :func:`render` draws a :class:`Scene` offscreen with PyVista/VTK into a PNG of the requested size.

Why VTK (through PyVista) and not Exudyn's raytracer: Exudyn draws the graphics of an Exudyn system, where the
modal track is one GenericODE2 node without geometry; every rail, sleeper and colour would have to be rebuilt as
Exudyn graphics data, and a colour bar and camera projection added by hand. VTK draws triangle meshes with per-point
scalars, a colour bar (scalar bar) and a perspective camera whose parameters we set from numbers. The PyPI wheels of
VTK 9.4 and newer choose their OpenGL window at run time: without a ``DISPLAY`` they open an EGL window on Mesa's
software rasteriser (llvmpipe), so nothing but ``pip install '.[render]'`` is needed on a machine whose Mesa EGL
libraries are installed (Debian packages libegl1, libegl-mesa0, libgl1-mesa-dri; ``.ci/run`` installs them when
they are missing). No X server, no Xvfb.

What is drawn and how it is simplified
--------------------------------------
* Rail heads: the contact profile of each rail line at every FE node of the line (rings 75 mm apart with the
  default grid), resampled to a fixed number of points per ring (chords of at most ``RING_SPACING``; the corner of a
  planed or cut head is kept as a point), so that neighbouring rings join into quadrilaterals. Each ring lies in the
  plane normal to its route at the station, as the contact sections do.
* Rail web and foot: the idealised 60E1 outline (:data:`turnout_fe.sections.OUTLINE_60E1`, three stacked
  rectangles) under the head, not a contact surface; check rails: the idealised 33C1 outline, top level with the
  running rails.
* Deformation: each ring moves rigidly with the translation (u_x, u_y, u_z) of its FE node, magnified by the
  scene's factor; the sections' rotations are not drawn. A sleeper box moves with the translation of its FE axis,
  linear between its nodes. Colour: |u| [mm] before magnification, on a colour bar from 0 to the largest |u| drawn.
"""
from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from contact.profiles import Profile
from contact.turnout_sections import TurnoutSections
from turnout_fe.assembly import TurnoutModel
from turnout_fe.sections import OUTLINE_33C1, OUTLINE_60E1, RailOutline

#: Longest chord of a resampled rail-head or wheel profile [m]: its sagitta on the 13 mm corner radius is 10 um.
RING_SPACING = 1.0e-3
#: Largest distance of a wheel's faceted surface from the true solid of revolution [m].
WHEEL_FACET_TOLERANCE = 0.1e-3
#: Route and wheel side whose contact sections give each running rail line its head (the rail is that side's own
#: rail or, for a stock rail beside a blade, a full head at its own distance).
RAIL_LINE_SECTION = {
    "main_right": ("main", "right"),
    "main_left": ("main", "left"),
    "nose_main": ("main", "left"),
    "div_left": ("diverging", "left"),
    "div_right": ("diverging", "right"),
    "nose_div": ("diverging", "right"),
}
#: Route and side of the running rail whose gauge side each check rail guards.
CHECK_RAIL_SIDE = {"check_main": ("main", "right"), "check_div": ("diverging", "left")}
CAMERAS = ("overview", "switch_panel", "wheel_on_blade", "crossing_nose")
#: Colours of undeformed parts and of the background (named VTK/Matplotlib colours).
STEEL, CONCRETE, WHEEL_STEEL, BACKGROUND = "lightsteelblue", "tan", "dimgray", "white"


@dataclass(frozen=True)
class Mesh:
    """A closed surface as points and polygons, with the displacement drawn at each point.

    Attributes
    ----------
    name : str
        Label (rail line, ``"sleepers"``, ``"wheelset 0"``).
    points : ndarray (n, 3)
        Undeformed point positions, global X, Y, Z [m].
    faces : ndarray of int (k,)
        Polygons in VTK's flat layout: the vertex count, then the point indices, for each polygon.
    displacement : ndarray (n, 3)
        Displacement of each point before magnification [m] (zeros for a body drawn undeformed).
    colour : str
        Colour of the body where it is not coloured by displacement.
    deformable : bool
        Whether the body is coloured by its displacement magnitude.
    """

    name: str
    points: np.ndarray
    faces: np.ndarray
    displacement: np.ndarray
    colour: str = STEEL
    deformable: bool = True

    def __post_init__(self) -> None:
        pts = np.asarray(self.points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3 or not np.all(np.isfinite(pts)):
            raise ValueError(f"Mesh {self.name!r}: points must be a finite (n, 3) array, got shape {pts.shape}")
        if np.shape(self.displacement) != pts.shape:
            raise ValueError(f"Mesh {self.name!r}: displacement has shape {np.shape(self.displacement)}, "
                             f"points {pts.shape}")
        faces = np.asarray(self.faces, dtype=np.int64)
        i = 0
        while i < faces.size:
            n = int(faces[i])
            if n < 3 or i + 1 + n > faces.size or np.any(faces[i + 1:i + 1 + n] >= pts.shape[0]) \
                    or np.any(faces[i + 1:i + 1 + n] < 0):
                raise ValueError(f"Mesh {self.name!r}: bad polygon at offset {i} of faces")
            i += n + 1
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "faces", faces)
        object.__setattr__(self, "displacement", np.asarray(self.displacement, dtype=float))

    def drawn_points(self, magnification: float) -> np.ndarray:
        """Point positions as drawn: undeformed plus `magnification` times the displacement [m]."""
        return self.points + magnification * self.displacement


@dataclass(frozen=True)
class Scene:
    """Bodies to draw and the magnification of their displacements.

    Attributes
    ----------
    meshes : tuple of Mesh
    magnification : float
        Factor on the displacements as drawn [-] (1 draws them at true scale).
    """

    meshes: tuple
    magnification: float = 1.0

    def __post_init__(self) -> None:
        if not all(isinstance(m, Mesh) for m in self.meshes):
            raise ValueError("Scene.meshes must be Mesh instances")
        if not (np.isfinite(self.magnification) and self.magnification > 0):
            raise ValueError(f"Scene.magnification must be finite and > 0, got {self.magnification!r}")

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lowest and highest drawn X, Y, Z over all meshes [m]."""
        pts = np.concatenate([m.drawn_points(self.magnification) for m in self.meshes])
        return pts.min(axis=0), pts.max(axis=0)

    def largest_displacement(self) -> float:
        """Largest |u| over the deformable meshes, before magnification [m]."""
        return max((float(np.linalg.norm(m.displacement, axis=1).max()) for m in self.meshes if m.deformable),
                   default=0.0)


@dataclass(frozen=True)
class Camera:
    """A perspective camera (VTK's convention: the view angle is the vertical field of view).

    Attributes
    ----------
    position, focal_point, view_up : ndarray (3,)
        Eye, the point looked at [m], and the direction that is up in the picture.
    view_angle : float
        Vertical field of view [deg], in (0, 180).
    """

    position: np.ndarray
    focal_point: np.ndarray
    view_up: np.ndarray
    view_angle: float = 30.0

    def __post_init__(self) -> None:
        for name in ("position", "focal_point", "view_up"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise ValueError(f"Camera.{name} must be three finite numbers, got {getattr(self, name)!r}")
            object.__setattr__(self, name, v)
        d = self.focal_point - self.position
        if np.linalg.norm(d) == 0 or np.linalg.norm(np.cross(d, self.view_up)) == 0:
            raise ValueError("Camera: focal_point must differ from position and view_up must not be along the view")
        if not (0 < self.view_angle < 180):
            raise ValueError(f"Camera.view_angle must be in (0, 180) degrees, got {self.view_angle!r}")


# ---- geometry ------------------------------------------------------------------------------------------------
def _resample(y: np.ndarray, z: np.ndarray, n: int) -> np.ndarray:
    """`n` points evenly spaced in chord length along the polyline (y, z), ends included; (n, 2)."""
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(y), np.diff(z)))])
    t = np.linspace(0.0, s[-1], n)
    return np.column_stack([np.interp(t, s, y), np.interp(t, s, z)])


def _head_parts(profile: Profile) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """Running surface and cut face of a rail-head profile: the face is the trailing run of points at the cut's
    lateral position (one point for a full head)."""
    y, z = profile.y, profile.z
    k = y.size - 1
    while k > 0 and y[k - 1] == y[-1]:
        k -= 1
    return (y[:k + 1], z[:k + 1]), (y[k:], z[k:])


def _outline_polygon(outline: RailOutline, with_head: bool) -> np.ndarray:
    """Counter-clockwise outline (u, z) of stacked rectangles, top of the head at z = 0 [m]; without the head, the
    web starts at the head's underside."""
    o = outline
    z_foot, z_web = -o.height, -o.height + o.foot_height
    z_top = -o.head_height
    pts = [(-o.foot_width / 2, z_foot), (o.foot_width / 2, z_foot), (o.foot_width / 2, z_web),
           (o.web_width / 2, z_web), (o.web_width / 2, z_top)]
    if with_head:
        pts += [(o.head_width / 2, z_top), (o.head_width / 2, 0.0), (-o.head_width / 2, 0.0),
                (-o.head_width / 2, z_top)]
    pts += [(-o.web_width / 2, z_top), (-o.web_width / 2, z_web), (-o.foot_width / 2, z_web)]
    return np.array(pts)


def _sweep_faces(n_rings: int, n_ring: int, closed_ring: bool, caps: bool) -> np.ndarray:
    """Quadrilaterals joining consecutive rings of `n_ring` points (and the two end polygons), VTK layout."""
    i = np.arange(n_rings - 1)[:, None] * n_ring
    j = np.arange(n_ring if closed_ring else n_ring - 1)[None, :]
    j1 = (j + 1) % n_ring
    quads = np.stack([i + j, i + j1, i + n_ring + j1, i + n_ring + j], axis=-1).reshape(-1, 4)
    parts = [np.column_stack([np.full(len(quads), 4), quads]).ravel()]
    if caps:
        parts.append(np.concatenate([[n_ring], np.arange(n_ring)[::-1]]))
        parts.append(np.concatenate([[n_ring], (n_rings - 1) * n_ring + np.arange(n_ring)]))
    return np.concatenate(parts)


def _place_rings(rings_uz: np.ndarray, x: np.ndarray, y_line: np.ndarray, u_line: np.ndarray, heading: np.ndarray,
                 sign: float) -> np.ndarray:
    """Global points of section rings given in a side frame (u towards the field side, z up) [m].

    Ring i lies in the plane normal to the route heading ``heading[i]`` through the line point (x[i], y_line[i]),
    where the side-frame lateral coordinate is ``u_line[i]``; ``sign`` is +1 on the left side, -1 on the right.
    """
    du = sign * (rings_uz[..., 0] - u_line[:, None])
    px = x[:, None] - du * np.sin(heading)[:, None]
    py = y_line[:, None] + du * np.cos(heading)[:, None]
    return np.stack([px, py, rings_uz[..., 1]], axis=-1)


def _node_translations(model: TurnoutModel, shapes: np.ndarray | None, q: np.ndarray | None) -> np.ndarray:
    """Translations (u_x, u_y, u_z) of every FE node, Φ q [m], (n_nodes, 3); zeros without a modal state."""
    n = model.dofs.n_nodes
    if shapes is None and q is None:
        return np.zeros((n, 3))
    if shapes is None or q is None:
        raise ValueError("track_scene: give both the full mode shapes and the modal state q, or neither")
    shapes = np.asarray(shapes, dtype=float)
    q = np.asarray(q, dtype=float)
    if shapes.ndim != 2 or shapes.shape[0] != 6 * n:
        raise ValueError(f"track_scene: mode shapes must be (6 n_nodes = {6 * n}, n_modes), got {shapes.shape}")
    if q.shape != (shapes.shape[1],):
        raise ValueError(f"track_scene: q must have one value per mode ({shapes.shape[1]}), got shape {q.shape}")
    return (shapes @ q).reshape(n, 6)[:, :3]


def _rail_meshes(sections: TurnoutSections, model: TurnoutModel, name: str, nodes: np.ndarray,
                 u_nodes: np.ndarray) -> list[Mesh]:
    """Head and base (web and foot) of running rail line `name` over its FE nodes `nodes`."""
    lay = sections.layout
    route, side = RAIL_LINE_SECTION[name]
    sign = 1.0 if side == "left" else -1.0
    x = model.dofs.node_xyz[nodes, 0]
    y_line = model.dofs.node_xyz[nodes, 1]
    heading = np.asarray(lay.route_centre(route, x)[1], dtype=float)
    rails = [next(r for r in sections.rails_at(route, side, float(xi)) if r.line == name) for xi in x]
    placements = [sections.placement(r) for r in rails]
    parts = [_head_parts(p.profile) for p in placements]
    run_len = max(np.hypot(np.diff(a[0]), np.diff(a[1])).sum() for a, _ in parts)
    face_len = max(np.hypot(np.diff(b[0]), np.diff(b[1])).sum() for _, b in parts)
    n_run = int(np.ceil(run_len / RING_SPACING)) + 1
    n_face = int(np.ceil(face_len / RING_SPACING)) + 1 if face_len > 0 else 1
    rings = []
    for p, (run, face) in zip(placements, parts):
        pts = np.concatenate([_resample(*run, n_run), _resample(*face, n_face)[1:]])
        rings.append(pts + [p.lateral_offset, p.height])
    rings = np.array(rings)
    u_line = np.array([r.lateral_offset for r in rails])
    u_centre = np.array([p.lateral_offset for p in placements])
    base = _outline_polygon(OUTLINE_60E1, with_head=False)
    base_rings = base[None, :, :] + np.column_stack([u_centre, np.zeros_like(u_centre)])[:, None, :]
    out = []
    for label, rr in (("head", rings), ("base", base_rings)):
        pts = _place_rings(rr, x, y_line, u_line, heading, sign)
        n_ring = rr.shape[1]
        out.append(Mesh(f"{name} {label}", pts.reshape(-1, 3), _sweep_faces(len(x), n_ring, True, True),
                        np.repeat(u_nodes[nodes], n_ring, axis=0)))
    return out


def _check_rail_mesh(lay, model: TurnoutModel, name: str, nodes: np.ndarray, u_nodes: np.ndarray) -> Mesh:
    """Check rail `name` as the idealised 33C1 outline swept along its FE nodes."""
    route, _ = CHECK_RAIL_SIDE[name]
    x = model.dofs.node_xyz[nodes, 0]
    y_line = model.dofs.node_xyz[nodes, 1]
    heading = np.asarray(lay.route_centre(route, x)[1], dtype=float)
    outline = _outline_polygon(OUTLINE_33C1, with_head=True)
    rings = np.broadcast_to(outline, (x.size,) + outline.shape)
    pts = _place_rings(rings, x, y_line, np.zeros(x.size), heading, 1.0)
    return Mesh(name, pts.reshape(-1, 3), _sweep_faces(x.size, len(outline), True, True),
                np.repeat(u_nodes[nodes], len(outline), axis=0))


def sleeper_boxes(model: TurnoutModel, x_range: tuple[float, float], u_nodes: np.ndarray | None = None) -> Mesh:
    """The sleepers whose centre line lies in `x_range` [m] as boxes: the layout's X and Y extent, the bearer's
    width and height (:class:`turnout_fe.assembly.TrackParameters`) about the FE sleeper axis.

    Parameters
    ----------
    model : TurnoutModel
    x_range : (float, float)
        Stations [m] of the scene.
    u_nodes : ndarray (n_nodes, 3), optional
        Translations of the FE nodes [m]; each box corner moves with the sleeper axis at its Y, linear between the
        sleeper's nodes.
    """
    lay, track = model.layout, model.track
    u_nodes = np.zeros((model.dofs.n_nodes, 3)) if u_nodes is None else u_nodes
    lo, hi = lay.sleeper_extent
    width = track.bearer.area / track.bearer_height
    ks = np.flatnonzero((lay.sleeper_x >= x_range[0] - 1e-9) & (lay.sleeper_x <= x_range[1] + 1e-9))
    owner, index, xyz = model.dofs.node_owner, model.dofs.node_index, model.dofs.node_xyz
    corner = np.array([[sx, sy, sz] for sz in (-1, 1) for sy in (-1, 1) for sx in (-1, 1)], dtype=float)
    box_faces = np.array([[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]])
    points, disp, faces = [], [], []
    for n, k in enumerate(ks):
        mine = np.flatnonzero((owner == "sleeper") & (index == k))
        mine = mine[np.argsort(xyz[mine, 1])]
        centre = np.array([lay.sleeper_x[k], 0.5 * (lo[k] + hi[k]), track.sleeper_axis_z])
        half = np.array([width / 2, 0.5 * (hi[k] - lo[k]), track.bearer_height / 2])
        p = centre + corner * half
        points.append(p)
        disp.append(np.column_stack([np.interp(p[:, 1], xyz[mine, 1], u_nodes[mine, c]) for c in range(3)]))
        faces.append(np.column_stack([np.full(6, 4), box_faces + 8 * n]).ravel())
    if not points:
        raise ValueError(f"sleeper_boxes: no sleeper in X = {x_range[0]}..{x_range[1]} m")
    return Mesh("sleepers", np.concatenate(points), np.concatenate(faces), np.concatenate(disp), CONCRETE)


def track_scene(model: TurnoutModel, x_range: tuple[float, float], *, shapes: np.ndarray | None = None,
                q: np.ndarray | None = None, magnification: float = 1.0,
                sections: TurnoutSections | None = None, wheelsets: tuple = ()) -> Scene:
    """The rails and sleepers of the turnout between two stations, displaced by a modal state.

    Parameters
    ----------
    model : TurnoutModel
        The FE model (node positions ``model.dofs.node_xyz``, rail lines ``model.dofs.line_nodes``).
    x_range : (float, float)
        First and last station of the scene [m]; every FE node of a rail line in it becomes a ring.
    shapes : ndarray (6 n_nodes, n_modes), optional
        Mode shapes on all nodal dofs (:meth:`turnout_fe.modal.ModalModel.full_shapes`).
    q : ndarray (n_modes,), optional
        Modal state [m kg^0.5, as the shapes' normalisation]; with `shapes`, u = Φ q at the nodes.
    magnification : float
        Factor on the displacements as drawn [-].
    sections : TurnoutSections, optional
        Contact sections (default: those of ``model.layout`` with the default inclination).
    wheelsets : tuple of Mesh
        Wheelset meshes already placed (:func:`wheelset_mesh`).

    Returns
    -------
    Scene
    """
    x0, x1 = float(x_range[0]), float(x_range[1])
    if not (x1 > x0):
        raise ValueError(f"track_scene: x_range must be increasing, got {x_range!r}")
    sections = sections if sections is not None else TurnoutSections(model.layout)
    u_nodes = _node_translations(model, shapes, q)
    meshes = []
    for name, nodes in model.dofs.line_nodes.items():
        xn = model.dofs.node_xyz[nodes, 0]
        nodes = nodes[(xn >= x0 - 1e-9) & (xn <= x1 + 1e-9)]
        if nodes.size < 2:
            continue
        if name in RAIL_LINE_SECTION:
            meshes += _rail_meshes(sections, model, name, nodes, u_nodes)
        else:
            meshes.append(_check_rail_mesh(model.layout, model, name, nodes, u_nodes))
    sx = model.layout.sleeper_x
    if np.any((sx >= x0 - 1e-9) & (sx <= x1 + 1e-9)):
        meshes.append(sleeper_boxes(model, (x0, x1), u_nodes))
    return Scene(tuple(meshes) + tuple(wheelsets), magnification)


def wheelset_mesh(wheel: Profile, *, radius: float = 0.46, flange_back_spacing: float = 1.360,
                  axle_radius: float = 0.08, position=(0.0, 0.0, 0.46), rotation=np.eye(3),
                  name: str = "wheelset") -> Mesh:
    """A wheelset: two wheels, solids of revolution of the wheel profile, on an axle.

    In the wheelset frame the axle is the y axis; the left wheel's profile coordinate y_p (towards the field side)
    lies at y = b + y_p and the right wheel's at y = -(b + y_p), with b = flange_back_spacing / 2 + the flange back's
    distance from the taping line (70 mm for S1002), and the wheel's radius is ``radius + z_p``. Each wheel's
    meridian is its profile closed down to the axle's radius; the number of facets keeps the faceted surface within
    :data:`WHEEL_FACET_TOLERANCE` of the true solid.

    Parameters
    ----------
    wheel : Profile
        Wheel profile (``kind="wheel"``), origin at the taping line.
    radius : float
        Nominal rolling radius r0 [m].
    flange_back_spacing : float
        Distance between the flange backs [m].
    axle_radius : float
        Radius of the axle [m].
    position : array_like (3,)
        Wheelset centre, global [m].
    rotation : array_like (3, 3)
        Wheelset frame to global.
    name : str
    """
    if wheel.kind != "wheel":
        raise ValueError(f"wheelset_mesh: profile {wheel.name!r} is a {wheel.kind} profile, not a wheel")
    for label, v in (("radius", radius), ("flange_back_spacing", flange_back_spacing), ("axle_radius", axle_radius)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"wheelset_mesh: {label} must be finite and > 0 m, got {v!r}")
    if axle_radius >= radius + wheel.z.min():
        raise ValueError(f"wheelset_mesh: axle_radius ({axle_radius} m) must be smaller than the wheel")
    rotation = np.asarray(rotation, dtype=float)
    if rotation.shape != (3, 3) or not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-9):
        raise ValueError("wheelset_mesh: rotation must be a 3 x 3 rotation matrix")
    b = flange_back_spacing / 2 - wheel.y.min()
    n_prof = int(np.ceil(wheel.length / RING_SPACING)) + 1
    tread = _resample(wheel.y, wheel.z, n_prof)
    r_max = radius + tread[:, 1].max()
    n_theta = int(np.ceil(np.pi / np.arccos(1.0 - WHEEL_FACET_TOLERANCE / r_max)))
    theta = np.linspace(0.0, 2 * np.pi, n_theta, endpoint=False)
    meridian_left = np.concatenate([np.column_stack([b + tread[:, 0], radius + tread[:, 1]]),
                                    [[b + tread[-1, 0], axle_radius], [b + tread[0, 0], axle_radius]]])
    meridian_right = meridian_left * [-1.0, 1.0]
    half_axle = b + tread[-1, 0] + 0.1
    axle = np.array([[-half_axle, axle_radius], [half_axle, axle_radius], [half_axle, 0.5 * axle_radius],
                     [-half_axle, 0.5 * axle_radius]])
    points, faces, n0 = [], [], 0
    for meridian in (meridian_left, meridian_right, axle):
        # rings of the sweep are the meridian turned to angle theta about the axle
        ring = np.stack([meridian[None, :, 1] * np.cos(theta)[:, None],
                         np.broadcast_to(meridian[None, :, 0], (n_theta, len(meridian))),
                         meridian[None, :, 1] * np.sin(theta)[:, None]], axis=-1)
        f = _sweep_faces(n_theta + 1, len(meridian), True, False)
        # close the sweep: the last ring is the first
        idx = np.arange((n_theta + 1) * len(meridian))
        idx[n_theta * len(meridian):] = np.arange(len(meridian))
        quads = f.reshape(-1, 5)
        quads[:, 1:] = idx[quads[:, 1:]] + n0
        points.append(ring.reshape(-1, 3))
        faces.append(quads.ravel())
        n0 += ring.shape[0] * ring.shape[1]
    pts = np.concatenate(points) @ rotation.T + np.asarray(position, dtype=float)
    return Mesh(name, pts, np.concatenate(faces), np.zeros_like(pts), WHEEL_STEEL, deformable=False)


# ---- camera --------------------------------------------------------------------------------------------------
def camera_preset(name: str, layout, *, target: tuple[float, float, float] | None = None,
                  x_range: tuple[float, float] | None = None) -> Camera:
    """A camera for one of the :data:`CAMERAS` views [m].

    Parameters
    ----------
    name : str
        ``"overview"``: oblique from the left, above and a little behind the middle of `x_range` (default: the
        whole layout);
        ``"switch_panel"``: from above over the switch panel (toe to heel); ``"wheel_on_blade"``: from in front of
        `target` (a wheel's contact point on the blade, default the right blade 2 m behind the toe) looking back
        along -X at rail level; ``"crossing_nose"``: from the left side at the nose tip, just above rail level.
    layout : TurnoutLayout
    target : (float, float, float), optional
        Point to look at [m] (every preset; defaults as above).
    x_range : (float, float), optional
        Stations of the overview [m].
    """
    if name not in CAMERAS:
        raise ValueError(f"unknown camera {name!r}; expected one of {CAMERAS}")
    up = (0.0, 0.0, 1.0)
    if name == "overview":
        x0, x1 = x_range if x_range is not None else (float(layout.grid_x[0]), float(layout.grid_x[-1]))
        # at least a bogie's length in view, so that a short scene is not filled by one wheel
        length = max(x1 - x0, 6.0)
        t = np.array(target if target is not None else (0.5 * (x0 + x1), 0.0, 0.0))
        return Camera(t + [-0.25 * length, 0.85 * length, 0.4 * length], t, up, 30.0)
    if name == "switch_panel":
        sw = layout.panel("switch")
        t = np.array(target if target is not None else (0.5 * (sw.start + sw.end), 0.0, 0.0))
        height = 0.5 * (sw.end - sw.start) / np.tan(np.deg2rad(15.0)) * 720 / 1280
        return Camera(t + [0.0, 0.0, max(height, 3.0)], t, (0.0, 1.0, 0.0), 30.0)
    if name == "wheel_on_blade":
        x_t = layout.x_toe + 2.0
        t = np.array(target if target is not None else (x_t, float(layout.rail_line("div_right").y_at(x_t)), 0.0))
        return Camera(t + [1.2, 0.35, 0.12], t, up, 30.0)
    x_t = layout.x_nose_tip
    t = np.array(target if target is not None else (x_t, float(layout.rail_line("nose_main").y_at(x_t)), 0.0))
    return Camera(t + [0.0, 1.5, 0.25], t, up, 30.0)


def project(points: np.ndarray, camera: Camera, size: tuple[int, int]) -> np.ndarray:
    """Pixel (column, row) of global points in a picture of `size` = (width, height) [px], row 0 at the top.

    The pinhole model of the camera: the focal length in pixels is half the picture height over tan(view_angle/2).
    """
    w, h = size
    d = camera.focal_point - camera.position
    d = d / np.linalg.norm(d)
    right = np.cross(d, camera.view_up)
    right = right / np.linalg.norm(right)
    up = np.cross(right, d)
    v = np.atleast_2d(points) - camera.position
    depth = v @ d
    if np.any(depth <= 0):
        raise ValueError("project: a point lies behind the camera")
    f = 0.5 * h / np.tan(np.deg2rad(camera.view_angle) / 2)
    return np.column_stack([0.5 * w + f * (v @ right) / depth, 0.5 * h - f * (v @ up) / depth])


# ---- rendering -----------------------------------------------------------------------------------------------
def _pyvista():
    """PyVista set up for offscreen rendering (EGL when there is no display, so VTK does not try an X server)."""
    if not os.environ.get("DISPLAY"):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    try:
        import pyvista as pv
    except ImportError as exc:  # the renderer is an optional extra
        raise ImportError("models.render needs PyVista: pip install 'turnout-sim[render]'") from exc
    pv.OFF_SCREEN = True
    return pv


def render(scene: Scene, path, camera: Camera, *, size: tuple[int, int] = (1280, 720), title: str = "") -> np.ndarray:
    """Draw `scene` offscreen into the PNG file `path` and return the picture.

    Deformable meshes are coloured by |u| [mm] before magnification, on a colour bar from 0 to the largest |u| in
    the scene (no colour bar when nothing is displaced); the magnification is stated on the picture.

    Parameters
    ----------
    scene : Scene
    path : str or Path
        PNG file to write.
    camera : Camera
    size : (int, int)
        Width and height of the picture [px].
    title : str
        Text in the top left corner (above the magnification).

    Returns
    -------
    ndarray (height, width, 3) of uint8
    """
    w, h = (int(v) for v in size)
    if w != size[0] or h != size[1] or w < 16 or h < 16:
        raise ValueError(f"render: size must be two integers >= 16 px, got {size!r}")
    pv = _pyvista()
    u_max = scene.largest_displacement()
    plotter = pv.Plotter(off_screen=True, window_size=(w, h))
    try:
        plotter.set_background(BACKGROUND)
        bar_done = False
        for m in scene.meshes:
            poly = pv.PolyData(m.drawn_points(scene.magnification), m.faces).triangulate()
            if m.deformable and u_max > 0:
                poly.point_data["|u| [mm]"] = np.linalg.norm(m.displacement, axis=1) * 1e3
                plotter.add_mesh(poly, scalars="|u| [mm]", cmap="viridis", clim=(0.0, u_max * 1e3),
                                 show_scalar_bar=not bar_done,
                                 scalar_bar_args={"title": "|u| [mm]", "vertical": True, "color": "black",
                                                  "fmt": "%.3g"})
                bar_done = True
            else:
                plotter.add_mesh(poly, color=m.colour)
        text = (title + "\n" if title else "") + f"displacements x {scene.magnification:g}"
        plotter.add_text(text, position="upper_left", font_size=10, color="black")
        plotter.camera_position = [tuple(camera.position), tuple(camera.focal_point), tuple(camera.view_up)]
        plotter.camera.view_angle = camera.view_angle
        plotter.reset_camera_clipping_range()
        image = plotter.screenshot(str(path), return_img=True)
    finally:
        plotter.close()
    return np.asarray(image)[..., :3]
