"""Scene builder: table, towel, clutter objects, lights and camera as one compiled MjModel.

Compiling a whole scene costs ~5-10 ms here, so every sample gets its own model with its
own towel size, stiffness and clutter set (no compromise on randomisation), while the
expensive GL context is reused by the renderer. Things that depend on where the towel
comes to rest (camera and light poses, clutter placement) are state or model fields that
are written after the simulation, not rebuilt.

Instance ids (instance mask): 0 background/table/room, 1 towel, 2 + k clutter object k,
100 + j table-top item j (hard negatives, simgen.room).

With ``SceneSpec.room`` set the table is finite and offset (``table_centre_xy``) inside a
furnished room (simgen.room); without it, the plain 1.5 m table at the origin.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from simgen.camera import CameraPose, Intrinsics
from simgen.cloth import TOWEL_NAME, ClothHandle, TowelParams, add_ellipsoid_grid, flexcomp_xml
from simgen.config import PhysicsConfig
from simgen.meshes import MESH_KINDS, make_mesh
from simgen.room import FIRST_ITEM_INSTANCE, PARK_Z, RoomSpec, add_room, segments_hit_boxes, world_boxes, yaw_quat
from simgen.towel_tag import TowelTag, add_towel_tag

PRIMITIVE_KINDS = ("box", "sphere", "cylinder", "capsule", "ellipsoid")
CLUTTER_KINDS = PRIMITIVE_KINDS + MESH_KINDS
TOWEL_INSTANCE = 1
FIRST_CLUTTER_INSTANCE = 2
CAMERA_NAME = "camera"
#: Where clutter waits (weightless, out of everything's way) until it is placed.
PARKING_XY = (3.0, 3.0)


@dataclass(frozen=True)
class ClutterObject:
    kind: str
    size: tuple[float, ...]        # geom size for primitives; (scale,) for meshes
    mass_kg: float
    friction: float
    on_towel: bool
    texture: np.ndarray = field(repr=False, compare=False)

    def half_height(self) -> float:
        if self.kind in MESH_KINDS:
            return make_mesh(self.kind).half_height * self.size[0]
        if self.kind in ("box", "ellipsoid"):
            return self.size[2]
        if self.kind == "sphere":
            return self.size[0]
        if self.kind == "cylinder":
            return self.size[1]
        return self.size[0] + self.size[1]  # capsule standing

    def footprint_radius(self) -> float:
        if self.kind in MESH_KINDS:
            return make_mesh(self.kind).radius * self.size[0]
        if self.kind in ("box", "ellipsoid"):
            return float(np.hypot(self.size[0], self.size[1]))
        return self.size[0]

    def as_meta(self) -> dict:
        return dict(kind=self.kind, size=list(self.size), mass_kg=self.mass_kg, friction=self.friction,
                    on_towel=self.on_towel)


@dataclass(frozen=True)
class LightParams:
    kind: str                      # directional | spot
    kelvin: float
    colour: tuple[float, float, float]
    diffuse: float
    direction: tuple[float, float, float]   # unit vector, pointing down towards the table
    offset_xy: tuple[float, float]           # light position relative to the towel centre
    height_m: float
    cutoff_deg: float
    castshadow: bool

    def as_meta(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


@dataclass
class SceneSpec:
    """Everything needed to build one scene; drawn by the sampler from its random stream."""

    towel: TowelParams
    towel_texture: np.ndarray
    table_texture: np.ndarray
    table_texture_repeat_m: float
    table_half_size_m: tuple[float, float]
    table_thickness_m: float
    table_friction: float
    clutter: list[ClutterObject]
    lights: list[LightParams]
    ambient: float
    headlight: float
    intrinsics: Intrinsics
    physics: PhysicsConfig
    shadow_size: int
    multisamples: int
    shadow_clip: float
    # the table top's centre (world xy, metres); the towel drops near the origin, so an offset
    # table puts it anywhere on the table
    table_centre_xy: tuple[float, float] = (0.0, 0.0)
    room: RoomSpec | None = None                  # None: the plain table, nothing around it
    towel_tag: TowelTag | None = None             # a loop or label at one towel corner (simgen.towel_tag)
    shadow_scale: float = 0.6                     # MuJoCo's map/shadowscale (spot shadow frustum / cutoff)


class Scene:
    """A compiled scene and named readouts of its parts."""

    def __init__(self, model: mujoco.MjModel, spec: SceneSpec) -> None:
        self.model = model
        self.spec = spec
        self.data = mujoco.MjData(model)
        self.cloth = ClothHandle(model, spec.towel)
        self.camera_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, CAMERA_NAME)
        self.table_geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "table")
        self.clutter_bodies = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"clutter_{k}")
                                        for k in range(len(spec.clutter))], dtype=int)
        self.clutter_qpos = np.array([model.jnt_qposadr[model.body_jntadr[b]] for b in self.clutter_bodies], int)
        self.clutter_dof = np.array([model.jnt_dofadr[model.body_jntadr[b]] for b in self.clutter_bodies], int)
        # geom id -> instance id; towel geoms (ellipsoid grid) are 1, clutter 2 + k, the rest 0
        inst = np.zeros(model.ngeom, dtype=np.int32)
        body_to_inst = {int(b): FIRST_CLUTTER_INSTANCE + k for k, b in enumerate(self.clutter_bodies)}
        for g in range(model.ngeom):
            b = int(model.geom_bodyid[g])
            if b in self.cloth.body_set:
                inst[g] = TOWEL_INSTANCE
            else:
                inst[g] = body_to_inst.get(b, 0)
        self.item_bodies = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, p.name)
                                     for p in (spec.room.items if spec.room else [])], dtype=int)
        for j, b in enumerate(self.item_bodies):
            inst[model.geom_bodyid == b] = FIRST_ITEM_INSTANCE + j
        self.geom_instance = inst
        # static room pieces that may be moved out of a view they block: (piece, body, home pose)
        self._movable: list[tuple] = []
        if spec.room is not None:
            for p in spec.room.furniture:
                b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, p.name)
                self._movable.append((p, b, np.asarray(p.pos, dtype=np.float64), p.yaw))
        self._item_pose: dict[int, tuple[np.ndarray, float]] = {}
        self.hidden_from_view: list[str] = []
        self.reset_clutter()

    # ------------------------------------------------------------------ state writers
    def reset_clutter(self) -> None:
        """Park every clutter object, weightless, far outside the table."""
        for k, b in enumerate(self.clutter_bodies):
            self.model.body_gravcomp[b] = 1.0
            q = self.clutter_qpos[k]
            self.data.qpos[q:q + 7] = [PARKING_XY[0] + 0.4 * k, PARKING_XY[1], 0.5, 1, 0, 0, 0]
            self.data.qvel[self.clutter_dof[k]:self.clutter_dof[k] + 6] = 0

    def place_clutter(self, k: int, position: np.ndarray, quat: np.ndarray) -> None:
        b = self.clutter_bodies[k]
        self.model.body_gravcomp[b] = 0.0
        q = self.clutter_qpos[k]
        self.data.qpos[q:q + 3] = position
        self.data.qpos[q + 3:q + 7] = quat
        self.data.qvel[self.clutter_dof[k]:self.clutter_dof[k] + 6] = 0

    def clutter_positions(self) -> np.ndarray:
        return np.array([self.data.qpos[q:q + 3] for q in self.clutter_qpos]).reshape(-1, 3)

    def place_item(self, j: int, xy: np.ndarray, yaw: float) -> None:
        """Put table-top item j (static) on the table top at ``xy`` turned by ``yaw`` (radians)."""
        b = self.item_bodies[j]
        self.model.body_pos[b] = [xy[0], xy[1], 0.0]
        self.model.body_quat[b] = yaw_quat(yaw)
        self._item_pose[j] = (np.array([xy[0], xy[1], 0.0]), float(yaw))

    def set_camera(self, pose: CameraPose) -> None:
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, pose.mujoco_matrix().flatten())
        self.model.cam_pos[self.camera_id] = pose.t
        self.model.cam_quat[self.camera_id] = quat
        self.clear_view()

    def set_lights(self, centre_xy: np.ndarray) -> None:
        """Place the lights relative to where the towel came to rest."""
        for i, light in enumerate(self.spec.lights):
            self.model.light_pos[i] = [centre_xy[0] + light.offset_xy[0], centre_xy[1] + light.offset_xy[1],
                                       light.height_m]
            self.model.light_dir[i] = light.direction
        self.clear_view()

    def clear_view(self) -> None:
        """Move room pieces out of the way of the current camera and lights (room scenes only).

        A furniture piece goes (for this view) when it holds the camera or a light, or stands
        between the camera and a towel corner or centre, or between a light and the towel
        centre; a placed table-top item when it holds the camera or hides the towel centre.
        So the towel is framed as a photographer would frame it, no corner is hidden by
        background (whose instance id 0 the labels could not name), and the lighting
        reaches the towel. Names of the moved pieces are in ``hidden_from_view``. Pure
        function of the state and poses, so rendering stays deterministic. (Culling pieces
        outside the view as well was tried: with the margin their shadows need, it moved
        1-5 of ~13 pieces and saved no measurable render time.)
        """
        if self.spec.room is None:
            return
        cam = np.asarray(self.model.cam_pos[self.camera_id], dtype=np.float64)
        pos = self.cloth.positions(self.data)
        centre = pos.mean(0)
        towel_points = np.vstack([pos[[c for c, _, _ in self.cloth.corner_vertices()]], centre])
        lights = np.asarray(self.model.light_pos, dtype=np.float64).reshape(-1, 3)
        self.hidden_from_view = []
        for piece, body, home, yaw in self._movable:
            c, h = world_boxes(piece, home, yaw)
            whole = _union(c, h)  # "holds": inside the piece's overall box, e.g. between a shelf's boards
            blocked = _holds(*whole, cam, 0.15) or any(_holds(*whole, p, 0.05) for p in lights) or \
                segments_hit_boxes(np.repeat(cam[None], len(towel_points), 0), towel_points, c, h).any() or \
                (len(lights) and segments_hit_boxes(lights, np.repeat(centre[None], len(lights), 0), c, h).any())
            self._show(body, home, yaw, not blocked, piece.name)
        for j, (home, yaw) in self._item_pose.items():
            piece, body = self.spec.room.items[j], self.item_bodies[j]
            c, h = world_boxes(piece, home, yaw)
            blocked = _holds(*_union(c, h), cam, 0.1) or segments_hit_boxes(cam[None], centre[None], c, h).any()
            self._show(body, home, yaw, not blocked, piece.name)

    def _show(self, body: int, home: np.ndarray, yaw: float, visible: bool, name: str) -> None:
        self.model.body_pos[body] = home if visible else [home[0], home[1], PARK_Z]
        self.model.body_quat[body] = yaw_quat(yaw)
        if not visible:
            self.hidden_from_view.append(name)


def _union(centres: np.ndarray, halves: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The axis-aligned box (centre (3,), half extents (3,)) around boxes (P, 3)."""
    lo, hi = (centres - halves).min(0), (centres + halves).max(0)
    return (lo + hi) / 2, (hi - lo) / 2


def _holds(centre: np.ndarray, half: np.ndarray, point: np.ndarray, margin: float) -> bool:
    """Whether ``point`` (3,) lies in the box grown by ``margin`` metres."""
    return bool((np.abs(point - centre) <= half + margin).all())


def _material(spec: mujoco.MjSpec, name: str, image: np.ndarray, **kwargs) -> None:
    h, w = image.shape[:2]
    tex = spec.add_texture(name=f"{name}_tex", type=mujoco.mjtTexture.mjTEXTURE_2D, width=w, height=h, nchannel=3)
    tex.data = np.ascontiguousarray(image, dtype=np.uint8).tobytes()
    mat = spec.add_material(name=name, **kwargs)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = f"{name}_tex"


_BASE_XML = """
<mujoco model="towel_scene">
  <option timestep="{dt}" integrator="discrete" solver="{solver}" tolerance="{tol}" iterations="{iters}"
          cone="{cone}" impratio="{impratio}"/>
  <size memory="48M"/>
  <statistic extent="1" center="0 0 0.2"/>
  <visual>
    <global offwidth="{w}" offheight="{h}" fovy="{fovy}"/>
    <quality shadowsize="{shadow}" offsamples="{msaa}"{quality}/>
    <map znear="0.02" zfar="10" shadowclip="{shadowclip}" shadowscale="{shadowscale}"/>
    <headlight diffuse="{head} {head} {head}" ambient="{amb} {amb} {amb}" specular="0 0 0"/>
  </visual>
  <worldbody>
    <geom name="table" type="plane" size="{tx} {ty} 0.05" pos="{tcx} {tcy} 0" material="table"
          friction="{tfric} 0.005 0.0001"/>
    {table_body}
    <camera name="{cam}" pos="0 0 1" fovy="{fovy}"/>
    {towel}
  </worldbody>
</mujoco>
"""


#: A room has ~100 geoms, each drawn once per pass (shadow maps, lit passes, segmentation).
#: MuJoCo's 28 slices per cylinder/capsule cost ~1.6 ms a geom here (llvmpipe, 2 lights),
#: 12 slices ~0.3 ms (a silhouette 3.4 % of the radius off: 1-2 mm on a tape roll, about a
#: pixel), and 2 quads per box face instead of 4 halve a box (MuJoCo lights per vertex, so
#: this only coarsens a spot light's pool on a box; the table top is the gridded plane).
_ROOM_QUALITY = ' numslices="12" numstacks="8" numquads="2"'


def build_scene(s: SceneSpec) -> Scene:
    """Compile the scene described by ``s``."""
    p = s.physics
    towel_xml = flexcomp_xml(s.towel, "towel", p.contact_solref, p.contact_solimp) if s.towel.model == "flexcomp" \
        else ""
    # the table top is a plane: infinite for contact, drawn as the table's size on a 5 cm grid
    # (MuJoCo lights per vertex, so a spot light's pool needs the grid). Underneath, the plain
    # table has a box for looks; a room's table (top box with edges, legs) is simgen.room's
    table_body = "" if s.room is not None else (
        f'<geom name="table_body" type="box" size="{s.table_half_size_m[0]} {s.table_half_size_m[1]} '
        f'{s.table_thickness_m / 2}" pos="0 0 {-s.table_thickness_m / 2 - 0.002}" rgba="0.3 0.25 0.2 1" '
        'contype="0" conaffinity="0"/>')
    xml = _BASE_XML.format(
        dt=p.timestep_s, solver=p.solver, tol=p.tolerance, iters=p.iterations, cone=p.cone, impratio=p.impratio,
        w=s.intrinsics.width, h=s.intrinsics.height, fovy=s.intrinsics.fovy_deg, shadow=s.shadow_size,
        shadowclip=s.shadow_clip, shadowscale=s.shadow_scale,
        msaa=s.multisamples, head=s.headlight, amb=s.ambient, tx=s.table_half_size_m[0], ty=s.table_half_size_m[1],
        tcx=s.table_centre_xy[0], tcy=s.table_centre_xy[1],
        quality=_ROOM_QUALITY if s.room is not None else "",
        table_body=table_body, tfric=s.table_friction, cam=CAMERA_NAME, towel=towel_xml)
    spec = mujoco.MjSpec.from_string(xml)
    _material(spec, "towel", s.towel_texture, specular=0.05, shininess=0.1)
    _material(spec, "table", s.table_texture, specular=0.2, shininess=0.3,
              texrepeat=[1.0 / s.table_texture_repeat_m, 1.0 / s.table_texture_repeat_m], texuniform=True)
    if s.towel.model == "ellipsoid_grid":
        add_ellipsoid_grid(spec, s.towel, "towel", p.contact_solref, p.contact_solimp)
    if s.towel_tag is not None:
        add_towel_tag(spec, s.towel_tag, s.towel)
    for k, obj in enumerate(s.clutter):
        _add_clutter(spec, k, obj, p)
    if s.room is not None:
        add_room(spec, s.room)
    for i, light in enumerate(s.lights):
        col = np.asarray(light.colour) * light.diffuse
        spec.worldbody.add_light(
            name=f"light_{i}", type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL if light.kind == "directional"
            else mujoco.mjtLightType.mjLIGHT_SPOT, pos=[0, 0, light.height_m], dir=list(light.direction),
            diffuse=col.tolist(), specular=(0.2 * col).tolist(), ambient=(0.3 * s.ambient * np.asarray(light.colour))
            .tolist(), castshadow=light.castshadow, cutoff=light.cutoff_deg, exponent=2.0)
    try:
        model = spec.compile()
    except ValueError as err:
        raise RuntimeError(f"MuJoCo could not compile the scene: {err}") from err
    return Scene(model, s)


def copy_settled_state(source: Scene, target: Scene) -> None:
    """Give ``target`` the physical state of ``source``, a scene built from the same towel,
    clutter and room (it may differ in textures, lights and frame): MuJoCo's integration
    state with plastic strain, and which clutter objects are active (weightless when parked)."""
    what = mujoco.mjtState.mjSTATE_INTEGRATION | mujoco.mjtState.mjSTATE_PLASTIC
    size = mujoco.mj_stateSize(source.model, what)
    if size != mujoco.mj_stateSize(target.model, what) or source.model.nbody != target.model.nbody:
        raise ValueError("copy_settled_state needs two scenes with the same bodies and degrees of freedom")
    state = np.empty(size)
    mujoco.mj_getState(source.model, source.data, state, what)
    mujoco.mj_setState(target.model, target.data, state, what)
    target.model.body_gravcomp[:] = source.model.body_gravcomp
    mujoco.mj_forward(target.model, target.data)


def _add_clutter(spec: mujoco.MjSpec, k: int, obj: ClutterObject, p: PhysicsConfig) -> None:
    name = f"clutter_{k}"
    _material(spec, f"{name}_mat", obj.texture, specular=0.3, shininess=0.4)
    body = spec.worldbody.add_body(name=name, pos=[PARKING_XY[0] + 0.4 * k, PARKING_XY[1], 0.5], gravcomp=1.0)
    body.add_freejoint(name=f"{name}_free")
    # condim 6 with rolling friction: spheres and cylinders on a crumpled towel come to rest
    common = dict(name=f"{name}_geom", mass=obj.mass_kg, friction=[obj.friction, 0.01, 0.003], condim=6,
                  material=f"{name}_mat", solref=list(p.contact_solref), solimp=list(p.contact_solimp) + [0.5, 2.0])
    if obj.kind in MESH_KINDS:
        mesh = make_mesh(obj.kind)
        m = spec.add_mesh(name=f"{name}_mesh")
        m.uservert = mesh.vertices.flatten().tolist()
        m.userface = mesh.faces.flatten().tolist()
        m.usertexcoord = mesh.texcoords.flatten().tolist()
        m.scale = [obj.size[0]] * 3
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname=f"{name}_mesh", **common)
        return
    gtype = {"box": mujoco.mjtGeom.mjGEOM_BOX, "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
             "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER, "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
             "ellipsoid": mujoco.mjtGeom.mjGEOM_ELLIPSOID}[obj.kind]
    size = list(obj.size) + [0.0] * (3 - len(obj.size))
    body.add_geom(type=gtype, size=size, **common)


__all__ = ["CLUTTER_KINDS", "ClutterObject", "LightParams", "Scene", "SceneSpec", "TOWEL_NAME", "build_scene",
           "copy_settled_state"]
