"""Offscreen pictures of turnout mode shapes: deformed rails and sleepers, magnified, coloured by |u|.

Two views, chosen by the dominant direction of the mode:

* ``"plan"`` (lateral modes): X–Y plan, each node moved by ``scale * (u_x, u_y)``. Rails are thin polylines,
  sleepers thick bars through their nodes. A rigid sleeper moving laterally slides along its own axis, so its
  lateral motion shows as the shift of its ends (and in the profile panel).
* ``"oblique"`` (vertical modes): an oblique parallel projection of the 3D turnout (Y receding, Z up, both
  stretched against X), each node moved by ``scale * u``.

Under the main view a profile panel plots the dominant component of the normalised shape against X for every
rail line (lines) and every sleeper node (grey dots), which shows rail against sleeper motion without
magnification tricks. Shapes passed in are normalised to max |u| = 1 over all nodes; colours are |u| on [0, 1].
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

from turnout_fe.assembly import TurnoutModel

VIEWS = ("plan", "oblique")
COMPONENT_NAMES = ("X (longitudinal)", "Y (lateral)", "Z (vertical)")
LINE_COLOURS = {"main_right": "tab:blue", "main_left": "tab:cyan", "div_left": "tab:red", "div_right": "tab:orange",
                "nose_main": "tab:purple", "nose_div": "tab:pink", "check_main": "tab:green", "check_div": "tab:olive"}
CMAP = "plasma"
#: Drawn size of the largest displacement [m]: plan view, oblique view.
PLAN_SCALE = 0.45
SPACE_SCALE = 0.9
#: Oblique view: page metres per metre of Y to the right and up, and of Z up.
OBLIQUE = (0.9, 0.55, 1.5)


@dataclass(frozen=True, eq=False)
class Wireframe:
    """What is drawn of the turnout: node positions and the node chains of rail lines and sleepers.

    Attributes
    ----------
    node_xyz : ndarray (n_nodes, 3)
        Undeformed node positions [m].
    rail_lines : dict[str, ndarray]
        Node ids along each rail line, by increasing X.
    sleepers : tuple of ndarray
        Node ids along each sleeper, by increasing Y.
    """

    node_xyz: np.ndarray
    rail_lines: dict
    sleepers: tuple

    @classmethod
    def from_model(cls, model: TurnoutModel) -> Wireframe:
        dm = model.dofs
        on_sleeper = np.flatnonzero(dm.node_owner == "sleeper")
        sleepers = []
        for k in np.unique(dm.node_index[on_sleeper]):
            ids = on_sleeper[dm.node_index[on_sleeper] == k]
            sleepers.append(ids[np.argsort(dm.node_xyz[ids, 1])])
        return cls(dm.node_xyz, dict(dm.line_nodes), tuple(sleepers))

    def cropped(self, x_min: float, x_max: float) -> tuple[Wireframe, np.ndarray]:
        """The part between stations `x_min` and `x_max` [m]: rail lines cut there, whole sleepers inside.

        Returns the cropped wireframe and the ids (into this one's nodes) of its nodes, to pick their
        displacements.
        """
        if not (x_max > x_min):
            raise ValueError(f"x_max ({x_max}) must exceed x_min ({x_min})")
        x = self.node_xyz[:, 0]
        inside = (x >= x_min) & (x <= x_max)
        rails = {name: ids[inside[ids]] for name, ids in self.rail_lines.items()}
        rails = {name: ids for name, ids in rails.items() if ids.size >= 2}
        sleepers = [ids for ids in self.sleepers if np.all(inside[ids])]
        if not rails:
            raise ValueError(f"no rail line has two nodes between X = {x_min} and {x_max} m")
        kept = np.unique(np.concatenate([*rails.values(), *sleepers]))
        new_id = np.full(x.size, -1)
        new_id[kept] = np.arange(kept.size)
        return Wireframe(self.node_xyz[kept], {n: new_id[ids] for n, ids in rails.items()},
                         tuple(new_id[ids] for ids in sleepers)), kept


def _segments(chains, points: np.ndarray, magnitude: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Segments (n_seg, 2, dim) of all chains and the mean |u| of each segment's two nodes."""
    segs = [np.stack([points[ids[:-1]], points[ids[1:]]], axis=1) for ids in chains]
    mags = [0.5 * (magnitude[ids[:-1]] + magnitude[ids[1:]]) for ids in chains]
    return np.concatenate(segs), np.concatenate(mags)


def _draw_wireframe(ax, wf: Wireframe, page0: np.ndarray, page: np.ndarray, magnitude: np.ndarray, norm: Normalize,
                    sleeper_width: float, rail_width: float) -> LineCollection:
    """The undeformed rails (page positions `page0`) dashed, and the sleepers and rails at `page` coloured by
    `magnitude`; returns the rails' LineCollection."""
    for ids in wf.rail_lines.values():
        ax.plot(page0[ids, 0], page0[ids, 1], color="0.75", lw=0.6, ls="--", zorder=1)
    segs, m = _segments(wf.sleepers, page, magnitude)
    ax.add_collection(LineCollection(segs, array=m, cmap=CMAP, norm=norm, lw=sleeper_width, alpha=0.8,
                                     capstyle="butt", zorder=2))
    segs, m = _segments(wf.rail_lines.values(), page, magnitude)
    rails = LineCollection(segs, array=m, cmap=CMAP, norm=norm, lw=rail_width, zorder=3)
    ax.add_collection(rails)
    return rails


def draw_plan(ax, wf: Wireframe, u: np.ndarray, scale: float = PLAN_SCALE):
    """Plan view of the deformed turnout on `ax`; returns the rail LineCollection (for a colour bar)."""
    mag = np.linalg.norm(u, axis=1)
    xy0 = wf.node_xyz[:, :2]
    xy = xy0 + scale * u[:, :2]
    rails = _draw_wireframe(ax, wf, xy0, xy, mag, Normalize(0.0, 1.0), sleeper_width=2.6, rail_width=1.6)
    for ids in wf.sleepers:
        ax.plot(xy[ids[[0, -1]], 0], xy[ids[[0, -1]], 1], "k.", ms=1.5, zorder=4)
    ax.set_xlim(xy0[:, 0].min() - 0.5, xy0[:, 0].max() + 0.5)
    ax.set_ylim(xy0[:, 1].min() - 1.2 * scale, xy0[:, 1].max() + 1.2 * scale)
    ax.set_xlabel("X along the main route [m]")
    ax.set_ylabel("Y [m]")
    ax.text(0.995, 0.02, f"max |u| drawn as {scale:.2f} m; dashed: undeformed rails; bars: sleepers",
            transform=ax.transAxes, ha="right", va="bottom", fontsize=7, color="0.3")
    return rails


def oblique_projection(p: np.ndarray, skew: float = OBLIQUE[0], depth: float = OBLIQUE[1],
                       height: float = OBLIQUE[2]) -> np.ndarray:
    """Oblique parallel projection of points (n, 3) onto the page: (X + skew Y, depth Y + height Z)."""
    return np.column_stack([p[:, 0] + skew * p[:, 1], depth * p[:, 1] + height * p[:, 2]])


def draw_oblique(ax, wf: Wireframe, u: np.ndarray, scale: float = SPACE_SCALE, skew: float = OBLIQUE[0],
                 depth: float = OBLIQUE[1], height: float = OBLIQUE[2], *, vmax: float = 1.0,
                 tick_step: float = 10.0, note: str | None = None):
    """Oblique 3D view of the deformed turnout on a 2D `ax`; returns the rail LineCollection (for a colour bar).

    X runs to the right at true scale, Y recedes up and to the right (``skew``, ``depth`` page metres per metre)
    and Z points up (``height`` page metres per metre), each node moved by ``scale * u`` [m per unit of u] before
    the projection. Colours are |u| on [0, `vmax`] (units of u); X ticks every `tick_step` [m] along the front;
    `note` replaces the caption's default end, which assumes a shape normalised to max |u| = 1.
    A parallel projection keeps the full width of the page for the 59 m turnout, which a perspective 3D box
    does not; a sleeper is a slanted bar whose vertical motion lifts it off its undeformed place.
    """
    if not (vmax > 0) or not (tick_step > 0):
        raise ValueError(f"vmax and tick_step must be > 0, got {vmax!r} and {tick_step!r}")
    mag = np.linalg.norm(u, axis=1)
    p0 = wf.node_xyz
    q0 = oblique_projection(p0, skew, depth, height)
    q = oblique_projection(p0 + scale * u, skew, depth, height)
    rails = _draw_wireframe(ax, wf, q0, q, mag, Normalize(0.0, vmax), sleeper_width=2.0, rail_width=1.5)
    # X scale along the front ends of the sleepers, and a 1 m Y / 0.5 m Z triad at the front left.
    lo = p0.min(axis=0)
    # + 0.0: np.ceil of a small negative number is -0.0, which would print as "-0"
    ticks = np.arange(np.ceil(lo[0] / tick_step) * tick_step + 0.0, p0[:, 0].max() + 1e-9, tick_step)
    front = np.column_stack([ticks, np.full(ticks.size, lo[1] - 0.3), np.full(ticks.size, lo[2])])
    yq = oblique_projection(np.array([[0.0, lo[1] - 0.3, lo[2]]]), skew, depth, height)[0, 1]
    for i, (xq, x) in enumerate(zip(oblique_projection(front, skew, depth, height)[:, 0], ticks)):
        ax.plot([xq, xq], [yq, yq - 0.12], color="k", lw=0.8)
        ax.text(xq, yq - 0.18, f"X = {x:g} m" if i == 0 else f"{x:g}", ha="center", va="top", fontsize=7)
    o = np.array([lo[0] - 3.0, lo[1], lo[2]])
    for d, label in ((np.array([0.0, 1.0, 0.0]), "Y 1 m"), (np.array([0.0, 0.0, 0.5]), "Z 0.5 m")):
        (x0, y0), (x1, y1) = oblique_projection(np.array([o, o + d]), skew, depth, height)
        ax.annotate("", xy=(x1, y1), xytext=(x0, y0), arrowprops=dict(arrowstyle="->", lw=0.8))
        ax.text(x1, y1, label, fontsize=7, ha="left" if d[1] else "right", va="bottom")
    box = np.concatenate([q0, q])
    ax.set_xlim(box[:, 0].min() - 4.0, box[:, 0].max() + 0.5)
    ax.set_ylim(min(box[:, 1].min(), yq) - 0.55, box[:, 1].max() + 0.2)
    ax.set_axis_off()
    if note is None:
        note = f"max |u| drawn as {scale:.2f} m; dashed: undeformed rails"
    ax.text(1.0, 1.0, f"oblique view: Y drawn x{depth:g} up and x{skew:g} right, Z x{height:g} up; {note}",
            transform=ax.transAxes, ha="right", va="top", fontsize=7, color="0.3")
    return rails


def draw_profile(ax, wf: Wireframe, u: np.ndarray, component: int) -> None:
    """Component `component` (0, 1, 2) of the normalised shape against X: rail lines and sleeper nodes."""
    on_sleeper = np.concatenate(wf.sleepers)
    ax.scatter(wf.node_xyz[on_sleeper, 0], u[on_sleeper, component], s=3, color="0.55", label="sleeper nodes",
               zorder=1)
    for name, ids in wf.rail_lines.items():
        ax.plot(wf.node_xyz[ids, 0], u[ids, component], color=LINE_COLOURS[name], lw=0.9, label=name, zorder=2)
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlim(wf.node_xyz[:, 0].min() - 0.5, wf.node_xyz[:, 0].max() + 0.5)
    ax.set_ylim(-1.05, 1.05)
    ax.set_xlabel("X along the main route [m]")
    ax.set_ylabel(f"u_{'xyz'[component]} / max|u|")
    ax.grid(alpha=0.3)
    ax.legend(ncol=9, fontsize=6.5, loc="upper center", bbox_to_anchor=(0.5, 1.25), frameon=False)


def _draw(ax, wf: Wireframe, u: np.ndarray, view: str):
    if view not in VIEWS:
        raise ValueError(f"unknown view {view!r}; expected one of {VIEWS}")
    return draw_oblique(ax, wf, u) if view == "oblique" else draw_plan(ax, wf, u)


def plot_mode(path: Path | str, wf: Wireframe, u: np.ndarray, *, view: str, component: int, title: str) -> Path:
    """One mode: deformed turnout (`view`) above the profile of `component`; saved as PNG at `path`.

    Parameters
    ----------
    u : ndarray (n_nodes, 3)
        Nodal translations of the mode, normalised to max |u| = 1.
    view : {"plan", "oblique"}
    component : int
        Component shown in the profile panel (1: Y, 2: Z).
    """
    if u.shape != wf.node_xyz.shape:
        raise ValueError(f"u must have shape {wf.node_xyz.shape} (n_nodes, 3), got {u.shape}")
    fig = Figure(figsize=(14, 6.6))
    FigureCanvasAgg(fig)
    gs = fig.add_gridspec(2, 2, height_ratios=(1.3, 1.0), width_ratios=(1.0, 0.012), hspace=0.38, wspace=0.02)
    rails = _draw(fig.add_subplot(gs[0, 0]), wf, u, view)
    fig.colorbar(rails, cax=fig.add_subplot(gs[0, 1]), label="|u| / max|u|")
    draw_profile(fig.add_subplot(gs[1, 0]), wf, u, component)
    fig.suptitle(title, fontsize=11)
    fig.subplots_adjust(left=0.05, right=0.95, top=0.93, bottom=0.08)
    path = Path(path)
    fig.savefig(path, dpi=130)
    return path


def plot_mode_gallery(path: Path | str, wf: Wireframe, shapes: np.ndarray, *, view: str, titles: list[str],
                      suptitle: str) -> Path:
    """Several modes stacked in one figure (as the paper's Figs. 9 and 10), one main view each.

    Parameters
    ----------
    shapes : ndarray (n_modes, n_nodes, 3)
        Normalised nodal translations.
    """
    if len(titles) != shapes.shape[0]:
        raise ValueError(f"need one title per mode: {len(titles)} titles for {shapes.shape[0]} modes")
    n = shapes.shape[0]
    fig = Figure(figsize=(14, 2.7 * n + 0.7))
    FigureCanvasAgg(fig)
    gs = fig.add_gridspec(n, 2, width_ratios=(1.0, 0.012), hspace=0.45, wspace=0.02)
    rails = None
    for i in range(n):
        ax = fig.add_subplot(gs[i, 0])
        rails = _draw(ax, wf, shapes[i], view)
        ax.set_title(titles[i], fontsize=10)
    fig.colorbar(rails, cax=fig.add_subplot(gs[:, 1]), label="|u| / max|u|")
    fig.suptitle(suptitle, fontsize=12)
    fig.subplots_adjust(left=0.05, right=0.95, top=1.0 - 0.9 / fig.get_figheight(), bottom=0.04)
    path = Path(path)
    fig.savefig(path, dpi=110)
    return path
