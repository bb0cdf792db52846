"""Cloth models: a MuJoCo flexcomp grid (default) and the paper's grid of ellipsoid bodies.

Both models are built flat at a rest pose and moved only through their state (qpos), so
the drop pose is not baked into the model. Every vertex is a body with three world-aligned
slide joints, hence its world position is ``rest + qpos[qpos_index]`` and its velocity is
``qvel[dof_index]`` for both models. :class:`ClothHandle` gives named readouts
(``positions``, ``corner_positions``) in the grid order (ix, iy) -> ix * ny + iy.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

CLOTH_MODELS = ("flexcomp", "ellipsoid_grid")
TOWEL_NAME = "towel"
#: Rest height of the flat towel inside the model; the state places it anywhere.
REST_HEIGHT_M = 1.0


@dataclass(frozen=True)
class TowelParams:
    """One towel's physical parameters (SI units), drawn by the sampler."""

    model: str
    size_m: tuple[float, float]
    grid: tuple[int, int]          # vertices along x and y
    mass_kg: float
    young_pa: float
    thickness_m: float
    poisson: float
    damping: float
    yield_strain: float
    friction: float
    radius_m: float
    selfcollide: str
    air_damping_per_s: float
    element_thickness_m: float
    tendon_stiffness: float
    tendon_damping: float

    @property
    def spacing_m(self) -> tuple[float, float]:
        return (self.size_m[0] / (self.grid[0] - 1), self.size_m[1] / (self.grid[1] - 1))

    def as_meta(self) -> dict:
        d = dict(self.__dict__)
        d["size_m"] = list(self.size_m)
        d["grid"] = list(self.grid)
        d["spacing_m"] = list(self.spacing_m)
        if self.model != "flexcomp":
            d["yield_strain"] = None
        return d


def flexcomp_xml(p: TowelParams, material: str, solref: tuple[float, float], solimp: tuple) -> str:
    """MJCF for a flexcomp grid towel; the spec API has no flexcomp builder, MJCF does."""
    nx, ny = p.grid
    sx, sy = p.spacing_m
    return f"""
    <flexcomp name="{TOWEL_NAME}" type="grid" dim="2" count="{nx} {ny} 1" spacing="{sx:.6f} {sy:.6f} 0.03"
              pos="0 0 {REST_HEIGHT_M}" radius="{p.radius_m}" mass="{p.mass_kg:.6f}" material="{material}">
      <elasticity young="{p.young_pa:.6g}" poisson="{p.poisson}" thickness="{p.thickness_m:.6g}" elastic2d="both"
                  damping="{p.damping}" yield="0 {p.yield_strain:.6g}"/>
      <contact selfcollide="{p.selfcollide}" condim="3" friction="{p.friction:.4f} 0.005 0.0001"
               solref="{solref[0]} {solref[1]}" solimp="{solimp[0]} {solimp[1]} {solimp[2]}"/>
    </flexcomp>"""


def add_ellipsoid_grid(spec: mujoco.MjSpec, p: TowelParams, material: str, solref, solimp) -> None:
    """The paper's cloth: a grid of flattened ellipsoid bodies tied by spring tendons.

    Each element is an axis-aligned ellipsoid (slide joints only, as in MuJoCo 2's grid
    composite); 4-neighbour and diagonal spatial tendons carry stretch and shear, and a
    tendon length limit keeps the cloth nearly inextensible. A skin over the element
    centres renders the surface with the towel texture.
    """
    nx, ny = p.grid
    sx, sy = p.spacing_m
    m_el = p.mass_kg / (nx * ny)
    world = spec.worldbody
    x0, y0 = -p.size_m[0] / 2, -p.size_m[1] / 2
    names = {}
    for ix in range(nx):
        for iy in range(ny):
            name = f"{TOWEL_NAME}_{ix}_{iy}"
            body = world.add_body(name=name, pos=[x0 + ix * sx, y0 + iy * sy, REST_HEIGHT_M])
            for axis, label in ((1, 0, 0), "x"), ((0, 1, 0), "y"), ((0, 0, 1), "z"):
                body.add_joint(name=f"{name}_{label}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=list(axis),
                               damping=p.damping)
            body.add_geom(name=f"{name}_g", type=mujoco.mjtGeom.mjGEOM_ELLIPSOID,
                          size=[0.55 * sx, 0.55 * sy, p.element_thickness_m], mass=m_el,
                          friction=[p.friction, 0.005, 0.0001], solref=list(solref),
                          solimp=list(solimp) + [0.5, 2.0], rgba=[1, 1, 1, 1],
                          group=3, contype=1, conaffinity=1)  # group 3: not drawn, but hit by rays
            names[ix, iy] = name
    for ix in range(nx):
        for iy in range(ny):
            for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1)):
                jx, jy = ix + dx, iy + dy
                if not (0 <= jx < nx and 0 <= jy < ny):
                    continue
                rest = float(np.hypot(dx * sx, dy * sy))
                # neighbouring elements overlap by design; only non-neighbours collide (folds)
                spec.add_exclude(bodyname1=names[ix, iy], bodyname2=names[jx, jy])
                t = spec.add_tendon(name=f"t_{ix}_{iy}_{jx}_{jy}", stiffness=p.tendon_stiffness,
                                    damping=p.tendon_damping, springlength=[rest, rest], limited=True,
                                    range=[0.0, 1.05 * rest], group=3)  # group 3: not drawn
                t.wrap_site(_site(spec, names[ix, iy]))
                t.wrap_site(_site(spec, names[jx, jy]))
    skin = spec.add_skin(name=f"{TOWEL_NAME}_skin", material=material, inflate=p.element_thickness_m * 0.5)
    verts, faces, uv = [], [], []
    for ix in range(nx):
        for iy in range(ny):
            verts.extend([0.0, 0.0, 0.0])
            uv.extend([ix / (nx - 1), iy / (ny - 1)])
    for ix in range(nx - 1):
        for iy in range(ny - 1):
            a, b, c, d = ix * ny + iy, (ix + 1) * ny + iy, (ix + 1) * ny + iy + 1, ix * ny + iy + 1
            faces.extend([a, b, c, a, c, d])
    skin.vert = verts
    skin.face = faces
    skin.texcoord = uv
    skin.bodyname = [names[ix, iy] for ix in range(nx) for iy in range(ny)]
    skin.bindpos = [0.0, 0.0, 0.0] * (nx * ny)
    skin.bindquat = [1.0, 0.0, 0.0, 0.0] * (nx * ny)
    skin.vertid = [[ix * ny + iy] for ix in range(nx) for iy in range(ny)]
    skin.vertweight = [[1.0] for _ in range(nx * ny)]


def _site(spec: mujoco.MjSpec, body_name: str) -> str:
    body = spec.body(body_name)
    site_name = f"{body_name}_s"
    if spec.site(site_name) is None:
        body.add_site(name=site_name, size=[0.001, 0.001, 0.001], group=4)
    return site_name


class ClothHandle:
    """Index bookkeeping and readouts for the towel inside a compiled model."""

    def __init__(self, model: mujoco.MjModel, params: TowelParams) -> None:
        self.params = params
        nx, ny = params.grid
        if params.model == "flexcomp":
            fid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_FLEX, TOWEL_NAME)
            adr, num = model.flex_vertadr[fid], model.flex_vertnum[fid]
            bodies = np.asarray(model.flex_vertbodyid[adr:adr + num])
            self.flex_id = int(fid)
        else:
            bodies = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{TOWEL_NAME}_{ix}_{iy}")
                               for ix in range(nx) for iy in range(ny)])
            self.flex_id = -1
        rest = model.body_pos[bodies].copy()
        # order vertices as ix * ny + iy from their rest coordinates, whatever the builder's order
        sx, sy = params.spacing_m
        ix = np.rint((rest[:, 0] - rest[:, 0].min()) / sx).astype(int)
        iy = np.rint((rest[:, 1] - rest[:, 1].min()) / sy).astype(int)
        order = np.argsort(ix * ny + iy, kind="stable")
        if len(bodies) != nx * ny or not np.array_equal((ix * ny + iy)[order], np.arange(nx * ny)):
            raise RuntimeError(f"towel grid bookkeeping failed: {len(bodies)} vertices for a {nx}x{ny} grid")
        self.bodies = bodies[order]
        self.rest = rest[order]
        jnt = model.body_jntadr[self.bodies]
        if not np.all(model.body_jntnum[self.bodies] == 3):
            raise RuntimeError("every towel vertex must have three slide joints")
        self.qpos_index = model.jnt_qposadr[jnt][:, None] + np.arange(3)[None, :]
        self.dof_index = model.jnt_dofadr[jnt][:, None] + np.arange(3)[None, :]
        self.body_set = set(int(b) for b in self.bodies)
        # air drag: damping proportional to each vertex's mass, so it is independent of grid size
        model.dof_damping[self.dof_index] = (model.body_mass[self.bodies] * params.air_damping_per_s)[:, None]

    @property
    def grid(self) -> tuple[int, int]:
        return self.params.grid

    def vertex(self, ix: int, iy: int) -> int:
        return ix * self.params.grid[1] + iy

    def corner_vertices(self) -> list[tuple[int, int, int]]:
        """For corners 0..3 at grid (0,0), (nx-1,0), (nx-1,ny-1), (0,ny-1): (corner, x-edge nbr, y-edge nbr)."""
        nx, ny = self.params.grid
        out = []
        for cx, cy in ((0, 0), (nx - 1, 0), (nx - 1, ny - 1), (0, ny - 1)):
            sx = 1 if cx == 0 else -1
            sy = 1 if cy == 0 else -1
            out.append((self.vertex(cx, cy), self.vertex(cx + sx, cy), self.vertex(cx, cy + sy)))
        return out

    def boundary_vertices(self) -> np.ndarray:
        nx, ny = self.params.grid
        return np.array([self.vertex(i, j) for i in range(nx) for j in range(ny)
                         if i in (0, nx - 1) or j in (0, ny - 1)])

    def patch(self, v: int, rings: int = 1) -> np.ndarray:
        """Vertex ids within ``rings`` grid steps of vertex ``v`` (a grasped patch)."""
        nx, ny = self.params.grid
        ix, iy = divmod(int(v), ny)
        return np.array([jx * ny + jy for jx in range(max(0, ix - rings), min(nx, ix + rings + 1))
                         for jy in range(max(0, iy - rings), min(ny, iy + rings + 1))])

    def positions(self, data: mujoco.MjData) -> np.ndarray:
        """World vertex positions (N, 3) in metres, valid even before mj_forward."""
        return self.rest + data.qpos[self.qpos_index]

    def velocities(self, data: mujoco.MjData) -> np.ndarray:
        """World vertex velocities (N, 3) in m/s."""
        return data.qvel[self.dof_index]

    def set_positions(self, data: mujoco.MjData, world: np.ndarray) -> None:
        data.qpos[self.qpos_index] = np.asarray(world) - self.rest
        data.qvel[self.dof_index] = 0.0

    def corner_positions(self, data: mujoco.MjData) -> np.ndarray:
        """The 4 corners (4, 3) in the order of :meth:`corner_vertices`."""
        return self.positions(data)[[c for c, _, _ in self.corner_vertices()]]
