"""Typed, strictly checked configuration sections for the sampler.

Hydra hands the sampler plain mappings (one per config group). Each is turned into a
frozen dataclass here, so a typo such as ``towel.masss=0.1`` fails at construction with
an error that names the full key and suggests the closest valid one, instead of being
silently ignored.
"""

from __future__ import annotations

import dataclasses
import difflib
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar


class ConfigError(ValueError):
    """A sampler config key is unknown, missing or has an invalid value; the message names the key."""


Range = tuple[float, float]


@dataclass(frozen=True)
class TowelConfig:
    """Cloth model and the ranges its physical parameters are drawn from (SI units)."""

    model: str = "flexcomp"                       # flexcomp | ellipsoid_grid
    side_range_m: Range = (0.24, 0.45)            # each side drawn independently
    grid_spacing_m: float = 0.03                  # distance between simulated vertices
    areal_density_range_kg_m2: Range = (0.15, 0.50)  # napkins ~0.15, bath towels ~0.5
    young_range_pa: Range = (1.0e7, 4.0e7)        # log-uniform; with thickness gives membrane + bending stiffness
    thickness_m: float = 2.3e-4
    poisson: float = 0.3
    damping: float = 0.01
    yield_range: Range = (0.0002, 0.001)          # bending plasticity: keeps folds and tucks instead of springing back
    friction_range: Range = (0.5, 1.0)
    radius_m: float = 0.003                       # collision radius of the cloth surface
    selfcollide: str = "auto"
    air_damping_per_s: float = 2.0                # vertex velocity damping rate (air drag), 1/s
    # per-model solver needs: the ellipsoid grid's 0.3 g elements on limited tendons need a 2 ms step
    timestep_s: float | None = None               # overrides crumple.physics.timestep_s when set
    contact_solref: tuple[float, float] | None = None  # overrides crumple.physics.contact_solref when set
    element_thickness_m: float = 0.004            # ellipsoid_grid: half-height of each ellipsoid element
    tendon_stiffness: float = 5.0                 # ellipsoid_grid: N/m of the neighbour springs (limits do the rest)
    tendon_damping: float = 0.002


@dataclass(frozen=True)
class ClutterConfig:
    probability: float = 0.5                      # fraction of samples with clutter (the real set: half)
    count_range: tuple[int, int] = (1, 5)
    on_towel_fraction: float = 0.5                # fraction of objects dropped onto the towel
    on_corner_fraction: float = 0.3               # of those, the fraction put near a towel corner
    kinds: tuple[str, ...] = ("box", "sphere", "cylinder", "capsule", "ellipsoid", "mug", "bottle", "can",
                              "carton")
    mass_range_kg: Range = (0.03, 0.15)            # light objects: cloth vertices weigh ~0.3 g
    scale_range: Range = (0.8, 1.25)              # multiplies each kind's nominal size
    friction_range: Range = (0.5, 1.0)


#: Table-top objects placed after settling (simgen.room): corners that are not towel corners.
HARD_NEGATIVE_KINDS = ("book", "paper", "box", "tray", "tape", "keyboard", "monitor", "cable")


@dataclass(frozen=True)
class FurnitureConfig:
    """How many of each static room piece a sample gets (inclusive count ranges).

    Every piece is visual only (no contact), so the counts cost build and render time, not
    physics; a piece that finds no free floor is left out.
    """

    chairs: tuple[int, int] = (0, 4)              # 4-legged or office chairs, mostly facing the table
    shelves: tuple[int, int] = (0, 2)             # against a wall, with books and boxes on the boards
    robot_arms: tuple[int, int] = (0, 1)          # a UR-like arm parked on a pedestal beside the table
    side_desks: tuple[int, int] = (0, 1)          # against a wall, with a monitor and a keyboard
    floor_boxes: tuple[int, int] = (0, 3)         # cardboard boxes and crates
    floor_cables: tuple[int, int] = (0, 2)        # capsule chains lying on the floor
    wall_boards: tuple[int, int] = (0, 2)         # whiteboards, posters, pin boards
    doors: tuple[int, int] = (0, 1)


@dataclass(frozen=True)
class HardNegativesConfig:
    """Static table-top objects with sharp (or round) corners, placed on free table after settling."""

    count_range: tuple[int, int] = (0, 6)
    kind_weights: dict[str, float] = field(default_factory=lambda: {
        "book": 1.0, "paper": 1.5, "box": 1.0, "tray": 0.5, "tape": 1.0, "keyboard": 0.4, "monitor": 0.15,
        "cable": 0.4})
    towel_clearance_m: float = 0.03               # from every towel vertex (> the 2.1 cm a 3 cm grid cell reaches)
    near_towel_fraction: float = 0.7              # put next to the towel (in view); the rest anywhere on the table
    max_tries: int = 40

    def __post_init__(self) -> None:
        check_weights(self.kind_weights, HARD_NEGATIVE_KINDS, "scene.room.hard_negatives.kind_weights")
        if self.count_range[0] < 0 or self.count_range[0] > self.count_range[1]:
            raise ConfigError(f"config key 'scene.room.hard_negatives.count_range' must be 0 <= low <= high, "
                              f"got {list(self.count_range)}")


@dataclass(frozen=True)
class RoomConfig:
    """A finite table with legs in a furnished room (simgen.room); ``enabled: false`` = the plain table.

    World convention: the towel drops near the origin and the table top is z = 0, so the
    table is offset instead (its centre is drawn so the drop point lies anywhere on it, a
    towel half-diagonal plus ``towel_edge_margin_m`` from every edge) and the floor is at
    z = -table height. Walls at least 1.9 m from the origin stay outside every camera up to
    1.6 m from the towel, and the closed room leaves no pixel without depth.
    """

    enabled: bool = False
    table_length_range_m: Range = (0.8, 1.8)
    table_width_range_m: Range = (0.6, 1.2)
    table_height_range_m: Range = (0.70, 0.80)
    table_top_thickness_range_m: Range = (0.018, 0.045)
    towel_edge_margin_m: float = 0.05
    wall_distance_range_m: Range = (1.9, 3.2)     # from the origin, drawn per wall
    ceiling_height_range_m: Range = (2.7, 3.2)    # above the floor; above the lights (1 m over the table)
    floor_texture_repeat_range_m: Range = (0.6, 1.6)
    wall_texture_repeat_range_m: Range = (0.8, 2.0)
    # texels per side of the floor, wall, paper and book textures; None = textures.room_resolution.
    # 256: the four cost ~16 ms a sample, 512 ~40 ms (most of the room's ~50 ms budget)
    texture_resolution: int | None = 256
    furniture: FurnitureConfig = field(default_factory=FurnitureConfig)
    hard_negatives: HardNegativesConfig = field(default_factory=HardNegativesConfig)

    def __post_init__(self) -> None:
        if self.wall_distance_range_m[0] < 1.9:
            raise ConfigError("config key 'scene.room.wall_distance_range_m' must start at >= 1.9 m: a closer "
                              f"wall can be behind the camera's position; got {list(self.wall_distance_range_m)}")


@dataclass(frozen=True)
class SceneConfig:
    table_half_size_m: tuple[float, float] = (0.75, 0.75)   # the plain table (room.enabled: false)
    table_thickness_m: float = 0.03
    table_friction_range: Range = (0.5, 1.0)
    clutter: ClutterConfig = field(default_factory=ClutterConfig)
    room: RoomConfig = field(default_factory=RoomConfig)


@dataclass(frozen=True)
class PhysicsConfig:
    """Solver settings; chosen for speed with stable cloth contact (see docs/simgen.md)."""

    # Measured here: an accurate CG solve (60 iterations, 1e-8) settles a towel far sooner than a
    # cheap one (15-30 iterations jitter and often never settle), which more than pays for itself
    # and allows a 5 ms step. See docs/simgen.md for the numbers.
    timestep_s: float = 0.0075
    solver: str = "CG"                            # CG | Newton (PGS is not supported with flex)
    iterations: int = 60
    motion_iterations: int = 60                   # CG iterations while falling / grasping (settling uses `iterations`)
    tolerance: float = 1e-8
    cone: str = "elliptic"                        # elliptic + impratio stops friction creep
    impratio: float = 10.0
    contact_solref: tuple[float, float] = (0.015, 1.0)  # time constant >= 2 timesteps
    contact_solimp: tuple[float, float, float] = (0.95, 0.99, 0.0005)


@dataclass(frozen=True)
class SettleConfig:
    speed_threshold_m_s: float = 0.08             # every vertex/object moved less than this * hold time ...
    hold_time_s: float = 0.08                     # ... in two consecutive windows of this length = settled
    max_time_s: float = 6.0                       # simulated-time budget for the whole sequence
    clutter_max_time_s: float = 1.5               # extra budget after clutter is placed
    # dynamic relaxation: once every action is done, vertex damping rises to this rate (1/s);
    # damping changes the path to rest, not where the towel comes to rest
    relax_damping_per_s: float = 8.0
    clutter_solver: str = "Newton"                # Newton | CG (crumple.physics), for the clutter phase
    clutter_tolerance: float = 1e-5
    explode_speed_m_s: float = 25.0
    penetration_tolerance_m: float = 0.006
    # a state past that tolerance is settled again with stiff contacts before it is rejected
    # (CrumpleSimulation._rescue_penetration); rescue_max_time_s 0: reject at once
    rescue_max_time_s: float = 0.6
    rescue_timestep_s: float = 0.0025
    rescue_solref_timeconst_s: float = 0.005
    # a targeted try is judged (and a miss abandoned) once every vertex is slower than this,
    # or this long after its last step: the flap must have landed, not the towel settled
    check_speed_m_s: float = 0.05
    check_after_max_s: float = 0.4


@dataclass(frozen=True)
class CrumpleConfig:
    """The simulated sequence: drop, in-air forces, grasp actions, folds, settling."""

    mode_weights: dict[str, float] = field(default_factory=lambda: {
        "drop": 0.2, "hang_drop": 0.2, "crumple": 0.3, "fold": 0.3})
    drop_height_m: float = 0.70
    drop_xy_jitter_m: float = 0.05
    tilt_max_deg: float = 60.0
    air_force_count_range: tuple[int, int] = (0, 3)
    air_force_weight_range: Range = (0.2, 0.8)    # in multiples of the towel weight, for 0.05-0.1 s
    action_count_range: tuple[int, int] = (1, 3)  # crumple mode: grasp actions after landing
    action_kinds: tuple[str, ...] = ("drag", "lift", "push", "tuck")  # tuck: a corner folded under
    fold_count_range: tuple[int, int] = (1, 2)
    fold_fraction_range: Range = (0.35, 0.75)     # fold line position; > 0.5 lays the flap over the far corners
    hang_time_range_s: Range = (0.6, 1.2)
    # recipe mode ("targeted"): aim each sample at a ViCoS configuration class (dataset_contract.configurations)
    target_classes: dict[str, float] = field(default_factory=lambda: {
        name: 1.0 for name in ("4_table", "2_cloth_2_table", "2_cloth_1_table", "2_table", "1_table_1_cloth",
                               "3_cloth_1_table", "1_cloth_1_table_crumpled", "2_cloth", "fold_1x", "fold_2x")})
    max_class_retries: int = 3                    # re-plans from the laid-down state when the class is missed
    class_retries: dict[str, int] = field(default_factory=dict)   # per-class max_class_retries
    # misses from one kept waypoint state before it is dropped and the recipe re-planned from the start
    waypoint_retries: int = 2
    # reject (reason class_missed) a configuration that ends, after its retries, in a class of
    # weight 0 or in none of the ten: for sets that must hold only some classes (crumple=folded_only)
    reject_missed_class: bool = False
    wrinkle_probability: float = 0.5             # chance of a push/twist step in a recipe
    lay_height_range_m: Range = (0.02, 0.08)      # recipes start from a towel spread out by hand
    lay_tilt_max_deg: float = 6.0
    step_pause_max_s: float = 0.3                 # wait after a step's grasps for the towel to slow down ...
    step_pause_speed_m_s: float = 0.15            # ... below this speed
    grasp_frequency_rad_s: float = 12.0           # PD natural frequency relative to the towel mass
    grasp_force_cap_weights: float = 4.0          # force cap in multiples of the towel's weight
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    settle: SettleConfig = field(default_factory=SettleConfig)


#: Lighting styles of ``lights.style_weights`` (simgen.sampler.TowelSampler._draw_lights).
LIGHT_STYLES = ("sun", "soft", "lamps")


@dataclass(frozen=True)
class LampLightsConfig:
    """Mixed lamps: 1-3 directional or spot lights of random colour, all casting shadows."""

    count_range: tuple[int, int] = (1, 3)
    spot_probability: float = 0.3
    kelvin_range: Range = (2000.0, 6500.0)
    zenith_max_deg: float = 55.0
    diffuse_range: Range = (0.4, 0.8)             # intensity of the first light; others are 0.3-0.6 of it
    ambient_range: Range = (0.05, 0.25)
    headlight_range: Range = (0.0, 0.2)
    spot_cutoff_range_deg: Range = (25.0, 50.0)


@dataclass(frozen=True)
class SunLightConfig:
    """Hard sun-like light: one strong directional light, low ambient, deep sharp shadows.

    A weak shadowless overhead fill (``sky_range``, bluish ``sky_kelvin``) stands for the sky,
    so shadowed cloth is dark but not black, as in a sunlit room.
    """

    zenith_range_deg: Range = (15.0, 60.0)
    kelvin_range: Range = (4800.0, 6500.0)
    diffuse_range: Range = (0.85, 1.15)
    ambient_range: Range = (0.02, 0.08)           # total ambient (simgen.sampler._scene_ambient)
    headlight_range: Range = (0.0, 0.05)
    sky_range: Range = (0.05, 0.20)
    sky_kelvin: float = 9000.0


@dataclass(frozen=True)
class SoftLightConfig:
    """Soft overhead light: several weaker lights from near the zenith, high ambient, faint shadows.

    Only the ``shadow_count`` strongest lights cast shadows: each shadow-casting light costs
    MuJoCo a shadow-map pass and an extra full render pass, and with this much ambient the
    shadows of the weaker ones would hardly show.
    """

    count_range: tuple[int, int] = (3, 5)
    zenith_max_deg: float = 30.0
    kelvin_range: Range = (3500.0, 6500.0)
    diffuse_total_range: Range = (0.40, 0.65)     # shared out among the lights
    ambient_range: Range = (0.22, 0.35)           # total ambient (simgen.sampler._scene_ambient)
    headlight_range: Range = (0.03, 0.10)
    shadow_count: int = 2


@dataclass(frozen=True)
class LightsConfig:
    """The lighting style of each sample, drawn from ``style_weights``, and each style's ranges.

    A style with weight 1 and the others 0 draws no style at all, so ``lights=lamps``
    reproduces the lights of generator versions before the styles existed.
    """

    style_weights: dict[str, float] = field(default_factory=lambda: {"sun": 1.0, "soft": 1.0, "lamps": 1.0})
    height_m: float = 1.0                         # the paper: light 1 m above the table
    shadows: bool = True
    lamps: LampLightsConfig = field(default_factory=LampLightsConfig)
    sun: SunLightConfig = field(default_factory=SunLightConfig)
    soft: SoftLightConfig = field(default_factory=SoftLightConfig)


@dataclass(frozen=True)
class TexturesConfig:
    split: str = "train"                          # train | test | all (see simgen/textures/__init__.py)
    resolution: int = 384                         # towel texture side (texels); clutter uses half
    table_resolution: int = 640                   # tiled table cover: <= 1.5 px per texel at 0.8 m repeat, 0.75 m
    room_resolution: int = 512                    # floor, wall, paper and book textures (TextureSource.floor...)
    towel_families: dict[str, float] = field(default_factory=lambda: {
        "plain_white": 2.0, "plain_pastel": 0.5, "checkered": 1.5, "stripes": 1.5, "waffle": 2.0, "linen": 1.0,
        "printed": 0.5})
    table_families: dict[str, float] = field(default_factory=lambda: {
        "wood": 1.0, "tablecloth": 1.5, "plain_desk": 1.0, "poster": 1.0, "photo": 1.0})
    floor_families: dict[str, float] = field(default_factory=lambda: {
        "floor_planks": 1.0, "floor_tiles": 1.0, "floor_carpet": 1.0, "floor_concrete": 1.0, "photo": 1.5})
    wall_families: dict[str, float] = field(default_factory=lambda: {
        "wall_paint": 2.0, "wall_stripes": 1.0, "wall_pattern": 1.0, "wall_brick": 1.0, "photo": 1.0})
    paper_families: dict[str, float] = field(default_factory=lambda: {
        "paper_printed": 2.0, "paper_ruled": 1.0, "photo": 0.5})
    book_families: dict[str, float] = field(default_factory=lambda: {"book_cover": 2.0, "photo": 1.0})
    hem_probability: float = 0.8                  # towels with a hemmed border
    logo_probability: float = 0.25                # towels with a printed logo and word
    tag_probability: float = 0.35                 # towels with a hanging loop or a sewn label at one corner
    user_image_dir: str | None = None             # optional folder of images used as extra textures
    user_image_probability: float = 0.0           # chance that a towel/table texture comes from that folder


@dataclass(frozen=True)
class CameraConfig:
    """The camera of each sample: intrinsics (pixels, pixel centres at integer coordinates) and pose.

    Intrinsics are either fixed (``width``, ``height`` and ``fx`` set: a real sensor, see
    conf/camera/kinect_v2.yaml) or drawn per sample: an aspect ratio (``aspect``, else from
    ``aspect_weights``), a short side of ``short_side`` pixels and a horizontal field of
    view from ``hfov_range_deg``. ``short_side`` also rescales a fixed camera, keeping its
    field of view (null: the fixed camera's own size; 512 for drawn frames). MuJoCo renders
    square pixels with a centred principal point only (simgen.camera.Intrinsics.create).

    Pose: looks at the towel plus ``target_jitter_m``; with ``towel_width_fraction_range``
    the towel's width in the image (a fraction of the frame width) is drawn and the distance
    follows, inside ``distance_range_m`` (simgen.camera.draw_pose); without it the distance
    is uniform. The defaults are a robot's camera: a small towel in a wide frame is as common
    as a close one.
    """

    width: int | None = None                      # fixed camera: width, height and fx together
    height: int | None = None
    fx: float | None = None
    fy: float | None = None                       # None = fx (square pixels)
    cx: float | None = None                       # None = image centre, (width - 1) / 2
    cy: float | None = None
    short_side: int | None = None                 # None: 512 for drawn frames, a fixed camera's own size
    aspect_weights: dict[str, float] = field(default_factory=lambda: {"1:1": 1.0, "4:3": 1.0, "16:9": 1.0})
    aspect: str | None = None                     # e.g. "16:9": every sample this aspect (overrides the weights)
    hfov_range_deg: Range = (55.0, 90.0)          # horizontal field of view of drawn frames
    distance_range_m: Range = (0.5, 1.6)
    towel_width_fraction_range: Range | None = (0.08, 0.70)   # None = distance uniform in its range
    elevation_range_deg: Range = (45.0, 90.0)
    azimuth_range_deg: Range = (0.0, 360.0)
    roll_range_deg: Range = (-8.0, 8.0)           # about the optical axis
    target_jitter_m: float = 0.03


@dataclass(frozen=True)
class EffectsConfig:
    """Camera effects applied to the RGB image only (labels are unaffected).

    Exposure and white balance act on every sample with their own probabilities (a real
    camera's auto exposure and auto white balance are never exact); noise, blur and JPEG
    come together, on a ``probability`` fraction of the samples.
    """

    exposure_probability: float = 0.8
    exposure_range: Range = (0.7, 1.4)            # gain on linear intensity
    white_balance_probability: float = 0.6
    white_balance_shift_range: Range = (-0.12, 0.12)  # log gain, + red / - blue (amber-blue, along the Planckian locus)
    white_balance_tint_range: Range = (-0.04, 0.04)   # log gain of green (green-magenta)
    probability: float = 0.0                      # noise, blur and JPEG
    noise_sigma_range: Range = (0.0, 6.0)         # Gaussian pixel noise, in 8-bit levels
    blur_probability: float = 0.3
    blur_sigma_range: Range = (0.3, 1.2)
    jpeg_probability: float = 0.3
    jpeg_quality_range: tuple[int, int] = (40, 90)


@dataclass(frozen=True)
class RenderConfig:
    shadow_size: int = 1024                       # shadow-map texels per metre of a fitted map's half-width (>= 1 m)
    # MuJoCo's map/shadowclip: half the width of a directional light's shadow map (x the 1 m
    # scene extent), centred on the towel. Near its edge the map gives acne fields and stray
    # shadows, so by default (None) it is fitted to each view: the ground seen in the image
    # reaches 0.7 of the half-width, clipped to shadow_clip_range (texels 1-5 mm at 1024;
    # measured in tests/simgen/test_render.py, trial in docs/simgen.md). A number fixes it.
    shadow_clip: float | None = None
    shadow_clip_range: Range = (0.5, 2.5)
    # MuJoCo's map/shadowscale: a spot light's shadow frustum is 2 x cutoff x this. Fitted per
    # view like shadow_clip by default (None); at MuJoCo's fixed 0.6 the frustum edge lies in
    # the lit cone of a wide view and shows the same artefacts, and past ~1.4 it lies outside
    # the cone, where nothing shows.
    shadow_scale: float | None = None
    shadow_scale_range: Range = (0.3, 1.5)
    multisamples: int = 4
    effects: EffectsConfig = field(default_factory=EffectsConfig)
    depth_noise: str = "none"                     # none | kinect_v2
    # fewer visible towel pixels -> no_towel_in_view; counted at 512x512 and scaled with the image
    # area, so a small frame (short side 256) does not reject the small towels it is asked for
    min_towel_pixels: int = 400
    visibility_depth_tolerance_m: float = 0.005   # corner vs rendered depth; see simgen/labels.py
    visibility_pixel_radius: int = 2
    # visible corners closer than this fraction of the short side are one label, the corner
    # nearest the camera: 7.7 px at 256, 15 px at 512 (simgen/labels.py hide_stacked)
    stacked_corner_separation: float = 0.03


T = TypeVar("T")


def parse_section(cls: type[T], values: Any, name: str) -> T:
    """Build dataclass ``cls`` from a mapping, naming ``name.key`` in every error."""
    if isinstance(values, cls):
        return values
    values = _plain(values)
    if values is None:
        values = {}
    if not isinstance(values, Mapping):
        raise ConfigError(f"config section '{name}' must be a mapping, got {type(values).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    hints = typing.get_type_hints(cls)
    unknown = [k for k in values if k not in fields and k != "_target_"]
    if unknown:
        key = unknown[0]
        close = difflib.get_close_matches(str(key), list(fields), n=1)
        hint = f"; did you mean '{name}.{close[0]}'?" if close else ""
        raise ConfigError(f"unknown config key '{name}.{key}'{hint} Valid keys: {', '.join(sorted(fields))}")
    kwargs = {}
    for key, value in values.items():
        if key == "_target_":
            continue
        kwargs[key] = _coerce(hints[key], value, f"{name}.{key}")
    return cls(**kwargs)


def _plain(values: Any) -> Any:
    try:
        from omegaconf import DictConfig, ListConfig, OmegaConf
    except ImportError:  # pragma: no cover - omegaconf is a dependency
        return values
    if isinstance(values, DictConfig | ListConfig):
        return OmegaConf.to_container(values, resolve=True)
    return values


def _coerce(hint: Any, value: Any, key: str) -> Any:
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if dataclasses.is_dataclass(hint):
        return parse_section(hint, value, key)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        inner = [a for a in args if a is not type(None)]
        return _coerce(inner[0], value, key)
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ConfigError(f"config key '{key}' must be a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(args[0], v, key) for v in value)
        if len(value) != len(args):
            raise ConfigError(f"config key '{key}' must have {len(args)} entries, got {list(value)!r}")
        return tuple(_coerce(a, v, key) for a, v in zip(args, value))
    if origin is dict:
        if not isinstance(value, Mapping):
            raise ConfigError(f"config key '{key}' must be a mapping, got {value!r}")
        return {str(k): _coerce(args[1], v, f"{key}.{k}") for k, v in value.items()}
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"config key '{key}' must be a number, got {value!r}")
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"config key '{key}' must be an integer, got {value!r}")
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"config key '{key}' must be true or false, got {value!r}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"config key '{key}' must be a string, got {value!r}")
        return value
    return value


def check_choice(value: str, choices: tuple[str, ...], key: str) -> None:
    if value not in choices:
        raise ConfigError(f"config key '{key}' is {value!r}; expected one of {', '.join(choices)}")


def check_weights(weights: dict[str, float], choices: tuple[str, ...], key: str) -> None:
    for name, w in weights.items():
        check_choice(name, choices, f"{key}.{name}")
        if w < 0:
            raise ConfigError(f"config key '{key}.{name}' must be >= 0, got {w}")
    if not weights or sum(weights.values()) <= 0:
        raise ConfigError(f"config key '{key}' needs at least one positive weight")
