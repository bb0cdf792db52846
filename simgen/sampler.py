"""TowelSampler: one labelled synthetic sample per (seed, index, attempt).

The sample is a pure function of (seed, index, attempt) and the config: all randomness
comes from ``np.random.SeedSequence([seed, index, attempt])``, split into independent
child streams per concern (towel, textures, clutter, lights, crumpling, camera, sensor
effects), so changing, say, the light count does not change the towel's trajectory.
Expensive resources (the GL context per resolution) live as long as the sampler.
"""

from __future__ import annotations

import copy
import dataclasses
import time
from typing import Any

import mujoco
import numpy as np

from dataset_contract.configurations import CONFIGURATION_CLASSES, check_class_weights
from simgen.camera import (
    CameraPose,
    Intrinsics,
    check_camera_config,
    draw_intrinsics,
    draw_pose,
    visible_ground_radius,
)
from simgen.cloth import CLOTH_MODELS, TowelParams
from simgen.clutter import draw_clutter, place_clutter
from simgen.colour import kelvin_to_rgb
from simgen.config import (
    LIGHT_STYLES,
    CameraConfig,
    ConfigError,
    CrumpleConfig,
    LightsConfig,
    RenderConfig,
    SceneConfig,
    TexturesConfig,
    TowelConfig,
    check_choice,
    check_weights,
    parse_section,
)
from simgen.configuration import ConfigurationState, classify_state
from simgen.crumple import CRUMPLE_MODES
from simgen.effects import DEPTH_NOISE_MODELS, apply_camera_effects, kinect_v2_depth
from simgen.item_placement import place_items
from simgen.labels import CornerLabel, hide_stacked, label_corners, visible_points, with_supports
from simgen.outcome import SampleOutcome
from simgen.physics import CrumpleSimulation, SimulationResult
from simgen.recipes import plan_recipe, recipe_waypoint
from simgen.render import OffscreenRenderer
from simgen.room import draw_room, plain_table_meta
from simgen.scene import (
    CLUTTER_KINDS,
    TOWEL_INSTANCE,
    LightParams,
    Scene,
    SceneSpec,
    build_scene,
    copy_settled_state,
)
from simgen.textures import SPLITS, TABLE_FAMILIES, TOWEL_FAMILIES, TextureSource
from simgen.towel_tag import draw_towel_tag
from simgen.version import GENERATOR_VERSION

# appended streams leave the earlier ones unchanged (SeedSequence.spawn child i depends only on i)
#: The ground seen in the image reaches this fraction of a fitted shadow map's half-width: MuJoCo's
#: directional shadow maps show acne fields and stray shadows near their edge (docs/simgen.md).
_SHADOW_MAP_FIT = 0.7

_STREAMS = ("towel", "textures", "clutter", "lights", "crumple", "camera", "effects", "placement", "room")
#: What a further view of a simulated configuration draws anew (SeedSequence([seed, configuration,
#: attempt, view])); view 0 uses the configuration's own streams, so one view per configuration
#: gives the very samples of a run without views.
_VIEW_STREAMS = ("textures", "lights", "camera", "effects", "room")

#: 1 / golden ratio: the step of the low-discrepancy sequence behind target_class.
_INVERSE_GOLDEN_RATIO = (5 ** 0.5 - 1) / 2


class _Laps:
    """CPU seconds per stage, added up between calls to :meth:`lap`."""

    def __init__(self, timing: dict[str, float]) -> None:
        self.timing = timing
        self._clock = time.process_time()

    def lap(self, key: str) -> None:
        now = time.process_time()
        self.timing[key] = self.timing.get(key, 0.0) + now - self._clock
        self._clock = now


@dataclasses.dataclass
class _SettledWorld:
    """One simulated configuration: its scene after physics (or why it was rejected), kept for its views."""

    key: tuple[int, int, int]        # (seed, configuration, attempt)
    scene: Scene
    spec: SceneSpec
    meta: dict[str, Any]
    state: ConfigurationState | None
    streams: dict[str, np.random.Generator]
    timing: dict[str, float]
    rejection: str | None


def _check_count(key: str, value: object, minimum: int) -> None:
    """A config count must be a true integer (not a bool or a float) of at least ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ConfigError(f"config key '{key}' must be an integer >= {minimum}, got {value!r}")


class TowelSampler:
    """Generates labelled towel samples; build it with hydra.utils.instantiate(cfg.sampler).

    Every argument is one config group as a mapping (or the matching dataclass); unknown
    keys raise :class:`simgen.config.ConfigError` naming the key.
    """

    def __init__(self, towel: Any = None, scene: Any = None, crumple: Any = None, lights: Any = None,
                 textures: Any = None, camera: Any = None, render: Any = None,
                 yaw_range_deg: tuple[float, float] = (0.0, 360.0), views_per_configuration: int = 1) -> None:
        self.towel = parse_section(TowelConfig, towel, "towel")
        self.scene = parse_section(SceneConfig, scene, "scene")
        self.crumple = parse_section(CrumpleConfig, crumple, "crumple")
        self.lights = parse_section(LightsConfig, lights, "lights")
        self.textures = parse_section(TexturesConfig, textures, "textures")
        self.camera = parse_section(CameraConfig, camera, "camera")
        self.render = parse_section(RenderConfig, render, "render")
        self.yaw_range_deg = tuple(float(v) for v in yaw_range_deg)
        if isinstance(views_per_configuration, bool) or not isinstance(views_per_configuration, int) \
                or views_per_configuration < 1:
            raise ConfigError(f"config key 'views_per_configuration' must be an integer >= 1, "
                              f"got {views_per_configuration!r}")
        self.views_per_configuration = views_per_configuration
        self._world: _SettledWorld | None = None
        self._validate()
        try:
            self._class_weights = check_class_weights(self.crumple.target_classes, "crumple.target_classes")
        except ValueError as err:
            raise ConfigError(str(err)) from None
        for name, retries in self.crumple.class_retries.items():
            if name not in CONFIGURATION_CLASSES:
                raise ConfigError(f"config key 'crumple.class_retries.{name}' is not a configuration class; "
                                  f"expected one of {', '.join(CONFIGURATION_CLASSES)}")
            _check_count(f"crumple.class_retries.{name}", retries, 0)
        _check_count("crumple.waypoint_retries", self.crumple.waypoint_retries, 1)
        check_camera_config(self.camera)
        t = self.textures
        self.texture_source = TextureSource.from_config(t)
        self._renderers: dict[tuple[int, int], OffscreenRenderer] = {}

    def _validate(self) -> None:
        check_choice(self.towel.model, CLOTH_MODELS, "towel.model")
        check_choice(self.textures.split, SPLITS, "textures.split")
        check_weights(self.textures.towel_families, TOWEL_FAMILIES, "textures.towel_families")
        check_weights(self.textures.table_families, TABLE_FAMILIES, "textures.table_families")
        check_weights(self.crumple.mode_weights, CRUMPLE_MODES, "crumple.mode_weights")
        check_choice(self.render.depth_noise, DEPTH_NOISE_MODELS, "render.depth_noise")
        check_weights(self.lights.style_weights, LIGHT_STYLES, "lights.style_weights")
        check_choice(self.crumple.physics.solver, ("CG", "Newton"), "crumple.physics.solver")
        for kind in self.scene.clutter.kinds:
            check_choice(kind, CLUTTER_KINDS, "scene.clutter.kinds")
        lo, hi = self.towel.side_range_m
        if not 0 < lo <= hi:
            raise ConfigError(f"config key 'towel.side_range_m' must be 0 < low <= high, got {[lo, hi]}")
        if self.towel.grid_spacing_m <= 0 or self.towel.grid_spacing_m > lo / 2:
            raise ConfigError(f"config key 'towel.grid_spacing_m' must be in (0, side/2], got "
                              f"{self.towel.grid_spacing_m}")

    # ------------------------------------------------------------------ public API
    def generate(self, seed: int, index: int, attempt: int = 0) -> SampleOutcome:
        """One attempt at sample ``index``; rejected attempts carry a reason, never raise.

        Sample ``index`` is view ``index % V`` of simulated configuration ``index // V``
        (V = ``views_per_configuration``). The configuration's physics depends only on
        (seed, configuration, attempt) and is kept for the next view, so the V views of a
        configuration cost one simulation; each view draws its own camera, lights, towel and
        table textures, hard-negative placement and sensor effects.
        """
        configuration, view = divmod(int(index), self.views_per_configuration)
        world, timing = self._settled_world(int(seed), configuration, int(attempt))
        meta = copy.deepcopy(world.meta)
        meta.update(index=int(index), views=dict(configuration_index=configuration, view=view,
                                                 per_configuration=self.views_per_configuration))
        if world.rejection is not None:
            return SampleOutcome.rejected(world.rejection, meta, timing)
        laps = _Laps(timing)
        if view == 0:
            scene = world.scene
            camera_rng, effects_rng = copy.deepcopy(world.streams["camera"]), copy.deepcopy(world.streams["effects"])
        else:
            scene, camera_rng, effects_rng = self._view_scene(world, meta, seed, configuration, attempt, view)
            laps.lap("build")
        return self._observe(scene, world.state, meta, camera_rng, effects_rng, laps)

    def _settled_world(self, seed: int, configuration: int, attempt: int) -> tuple[_SettledWorld, dict[str, float]]:
        """The simulated configuration (cached for its other views) and the CPU it cost now."""
        key = (seed, configuration, attempt)
        if self._world is not None and self._world.key == key:
            return self._world, dict(build=0.0, simulate=0.0, render=0.0, label=0.0)
        self._world = None  # free the previous scene before building the next
        world = self._simulate(seed, configuration, attempt)
        self._world = world
        return world, dict(world.timing)

    def _simulate(self, seed: int, configuration: int, attempt: int) -> _SettledWorld:
        streams = self.streams(seed, configuration, attempt)
        laps = _Laps(dict(build=0.0, simulate=0.0, render=0.0, label=0.0))
        meta: dict[str, Any] = dict(seed=int(seed), index=int(configuration), attempt=int(attempt),
                                    generator_version=GENERATOR_VERSION)
        key = (seed, configuration, attempt)

        scene_spec, draws = self._draw_scene(streams)
        meta.update(draws)
        scene = build_scene(scene_spec)
        laps.lap("build")

        mode_names = sorted(self.crumple.mode_weights)
        weights = np.array([self.crumple.mode_weights[n] for n in mode_names])
        mode = mode_names[streams["crumple"].choice(len(mode_names), p=weights / weights.sum())]
        sim = CrumpleSimulation(scene, self.crumple, self.yaw_range_deg)
        target = None
        if mode == "targeted":
            target = self.target_class(seed, configuration)
            result, state, tries = self._run_targeted(sim, streams["crumple"], target)
        else:
            result = sim.run(streams["crumple"], mode)
            state, tries = (self._classify(scene, result.folds) if result.ok else None), []
        laps.timing.update({f"primitive/{k}": v for k, v in sim.primitive_cpu.items()})
        meta["crumple"] = dict(mode=mode, actions=result.actions, start=result.start_pose, folds=result.folds,
                               steps=result.steps, sim_time_s=result.sim_time_s)
        if state is not None:
            meta["configuration"] = dict(state.as_meta(), target=target, retries=max(len(tries) - 1, 0),
                                         tries=tries)
        meta["tags"] = self._tags(meta, mode)

        def world(rejection: str | None = None) -> _SettledWorld:
            laps.lap("simulate")
            return _SettledWorld(key=key, scene=scene, spec=scene_spec, meta=meta, state=state, streams=streams,
                                 timing=laps.timing, rejection=rejection)

        if not result.ok:
            return world(result.reason)
        if scene_spec.clutter:
            meta["clutter"] = place_clutter(streams["placement"], scene, self.scene.clutter.on_corner_fraction)
            t_placed = float(scene.data.time)
            reason = sim.settle_clutter()
            # only simulated quantities here: meta must be a pure function of (seed, index, attempt)
            meta["crumple"].update(steps=sim.steps, sim_time_s=float(scene.data.time),
                                   clutter_phase_s=float(scene.data.time) - t_placed)
            if reason is not None:
                return world(reason)
            if state is not None:  # objects dropped on the towel may have moved it: label the final state
                state = self._classify(scene, result.folds)
                meta["configuration"].update(state.as_meta())
                meta["tags"]["configuration"] = state.name
        if self.crumple.reject_missed_class and state is not None and self._class_weights.get(state.name, 0.0) <= 0:
            return world("class_missed")
        if scene_spec.room is not None:  # static hard negatives on free table, once everything has settled
            self._place_hard_negatives(streams["room"], scene, meta)
        return world()

    def _view_scene(self, world: _SettledWorld, meta: dict, seed: int, configuration: int, attempt: int,
                    view: int) -> tuple[Scene, np.random.Generator, np.random.Generator]:
        """The settled configuration in a scene of its own with this view's textures, lights,
        frame and hard negatives (a recompile with the same bodies, then the state copied)."""
        children = np.random.SeedSequence([seed, configuration, attempt, view]).spawn(len(_VIEW_STREAMS))
        rng = {name: np.random.default_rng(child) for name, child in zip(_VIEW_STREAMS, children)}
        towel_family, towel_tex, towel_details = self.texture_source.towel_with_details(
            rng["textures"], world.spec.towel.size_m)
        table_family, table_tex = self.texture_source.table(rng["textures"])
        repeat = float(rng["textures"].uniform(0.25, 0.8))
        lights, light_meta = self._draw_lights(rng["lights"])
        intrinsics, camera_model = draw_intrinsics(rng["camera"], self.camera)
        spec = dataclasses.replace(world.spec, towel_texture=towel_tex, table_texture=table_tex,
                                   table_texture_repeat_m=repeat, lights=lights, ambient=light_meta["ambient"],
                                   headlight=light_meta["headlight"], intrinsics=intrinsics)
        meta["textures"].update(towel=towel_family, table=table_family, table_repeat_m=repeat,
                                towel_details=towel_details)
        meta["lights"] = light_meta
        meta["camera"] = dict(intrinsics=intrinsics.as_meta(), draw=camera_model)
        tags = self._tags(meta, meta["crumple"]["mode"])
        meta["tags"] = {**meta["tags"], **{k: v for k, v in tags.items() if k != "configuration"}}
        scene = build_scene(spec)
        copy_settled_state(world.scene, scene)
        if spec.room is not None:
            self._place_hard_negatives(rng["room"], scene, meta)
        return scene, rng["camera"], rng["effects"]

    def _place_hard_negatives(self, rng: np.random.Generator, scene: Scene, meta: dict) -> None:
        meta["scene"]["hard_negatives"] = place_items(rng, scene, self.scene.room.hard_negatives)
        meta["tags"]["hard_negatives"] = str(sum(h["placed"] for h in meta["scene"]["hard_negatives"]))

    def _observe(self, scene: Scene, state: ConfigurationState | None, meta: dict, camera_rng: np.random.Generator,
                 effects_rng: np.random.Generator, laps: _Laps) -> SampleOutcome:
        """Frame the settled towel, render, label and add sensor effects."""
        intr = scene.spec.intrinsics
        pose, draw = draw_pose(camera_rng, scene.cloth.positions(scene.data), intr, self.camera)
        rgb, depth, instance = self.render_view(scene, pose)
        meta["camera"]["pose"] = pose.as_meta()
        meta["camera"]["draw"].update(draw)
        meta["render"] = dict(zero_depth_fraction=float(np.mean(depth <= 0)),
                              shadow_clip=float(scene.model.vis.map.shadowclip),
                              shadow_scale=float(scene.model.vis.map.shadowscale),
                              shadow_size=int(scene.model.vis.quality.shadowsize))
        meta["tags"].update(self._camera_tags(meta["camera"]["draw"]))
        laps.lap("render")
        towel_mask = instance == TOWEL_INSTANCE
        if int(towel_mask.sum()) < self.render.min_towel_pixels * intr.width * intr.height / 512 ** 2:
            return SampleOutcome.rejected("no_towel_in_view", meta, laps.timing)

        labels = self.label(scene, pose, depth, instance)
        if state is not None:
            labels = with_supports(labels, state.supports)
        labels = hide_stacked(labels, self.render.stacked_corner_separation * min(intr.width, intr.height))
        points = visible_points(labels)
        meta["corners"] = [lb.as_meta() for lb in labels]
        meta["num_visible_corners"] = int(len(points))
        meta["towel_pixels"] = int(towel_mask.sum())
        meta["tags"]["visible_corners"] = str(len(points))
        laps.lap("label")

        rgb_out, effects = apply_camera_effects(rgb, effects_rng, self.render.effects)
        depth_out = kinect_v2_depth(depth, effects_rng) if self.render.depth_noise == "kinect_v2" else depth
        meta["sensor"] = dict(camera_effects=effects, depth_noise=self.render.depth_noise)
        laps.lap("render")
        return SampleOutcome(accepted=True, rgb=rgb_out, depth_m=depth_out, towel_mask=towel_mask,
                             instance_mask=instance, points=points, meta=meta, timing=laps.timing)

    def close(self) -> None:
        self._world = None
        for r in self._renderers.values():
            r.close()
        self._renderers.clear()

    def __enter__(self) -> TowelSampler:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ pieces
    def renderer(self, intrinsics: Intrinsics) -> OffscreenRenderer:
        """The renderer (one GL context) for this image size, made on first use."""
        key = (intrinsics.width, intrinsics.height)
        if key not in self._renderers:
            self._renderers[key] = OffscreenRenderer(*key)
        return self._renderers[key]

    @staticmethod
    def streams(seed: int, index: int, attempt: int = 0) -> dict[str, np.random.Generator]:
        """Independent random streams of one attempt, from SeedSequence([seed, index, attempt])."""
        children = np.random.SeedSequence([int(seed), int(index), int(attempt)]).spawn(len(_STREAMS))
        return {name: np.random.default_rng(child) for name, child in zip(_STREAMS, children)}

    def scene_spec(self, seed: int, index: int, attempt: int = 0) -> SceneSpec:
        """The scene description that :meth:`generate` would build for this attempt."""
        return self._draw_scene(self.streams(seed, index, attempt))[0]

    def render_view(self, scene: Scene, pose: CameraPose) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Clean RGB (H, W, 3) uint8, depth (H, W) float32 metres, instance ids (H, W) uint8 from ``pose``."""
        scene.set_camera(pose)
        centre = scene.cloth.positions(scene.data)[:, :2].mean(0)
        scene.set_lights(centre)
        self._fit_shadow_maps(scene, pose, centre)
        mujoco.mj_forward(scene.model, scene.data)
        return self.renderer(scene.spec.intrinsics).render(scene)

    def _fit_shadow_maps(self, scene: Scene, pose: CameraPose, centre_xy: np.ndarray) -> None:
        """Size the shadow maps to this view (render.shadow_clip / shadow_scale None = fitted).

        MuJoCo's shadow maps show acne fields and stray shadows near their edge, and a map
        much larger than the view wastes its texels (staircase edges). So each map is made
        just large enough that the ground seen in the image, out to ``radius`` from the
        towel, reaches ``_SHADOW_MAP_FIT`` of its half-width: for directional lights the
        orthographic half-width (map/shadowclip), for spot lights the frustum's half-angle
        (map/shadowscale x cutoff; one scale for all spots, the largest any needs). A map
        wider than 1 m gets proportionally more texels (``shadow_size`` per metre of
        half-width), so a view that sees far does not coarsen the shadows next to the towel.
        """
        r = self.render
        lo, hi = r.shadow_clip_range
        radius = visible_ground_radius(scene.spec.intrinsics, pose, centre_xy, hi * _SHADOW_MAP_FIT)
        reach = radius / _SHADOW_MAP_FIT
        if r.shadow_clip is None:
            clip = float(np.clip(reach, lo, hi))
            scene.model.vis.map.shadowclip = clip
            scene.model.vis.quality.shadowsize = int(round(r.shadow_size * max(1.0, clip)))
        spots = [i for i, light in enumerate(scene.spec.lights) if light.kind == "spot"]
        if r.shadow_scale is None and spots:
            scales = []
            for i in spots:
                along = float(np.linalg.norm(scene.model.light_pos[i] - np.r_[centre_xy, 0.0]))
                scales.append(np.degrees(np.arctan2(reach, along)) / scene.spec.lights[i].cutoff_deg)
            scene.model.vis.map.shadowscale = float(np.clip(max(scales), *r.shadow_scale_range))

    def label(self, scene: Scene, pose: CameraPose, depth: np.ndarray, instance: np.ndarray) -> list[CornerLabel]:
        """Corner labels of the scene's current state seen from ``pose`` (clean depth and instances)."""
        return label_corners(scene, scene.spec.intrinsics, pose, depth, instance,
                             self.render.visibility_depth_tolerance_m, self.render.visibility_pixel_radius)

    def target_class(self, seed: int, index: int) -> str:
        """The configuration class configuration ``index`` aims at; the same for every attempt,
        so physics rejections cannot tilt the class distribution.

        Stratified, not drawn independently: configuration c takes the class whose share of
        the weights' cumulative distribution holds u_c = frac(offset + c / golden ratio), the
        offset drawn from the seed. That sequence fills [0, 1) evenly at every length, so any
        N consecutive configurations (a small set, a shard's run) aim at each class within
        about one configuration of its share; independent draws miss by sqrt(N p) (a
        60-configuration set at ten uniform classes: one class aimed at once, another 16 times)."""
        names = sorted(self._class_weights)
        weights = np.array([self._class_weights[n] for n in names], dtype=np.float64)
        offset = np.random.default_rng(np.random.SeedSequence([int(seed), 2**32 - 1, 7])).random()
        u = (offset + int(index) * _INVERSE_GOLDEN_RATIO) % 1.0
        cumulative = np.cumsum(weights) / weights.sum()
        return names[min(int(np.searchsorted(cumulative, u, side="right")), len(names) - 1)]

    def _classify(self, scene: Scene, folds: int) -> ConfigurationState:
        cloth = scene.cloth
        return classify_state(cloth.positions(scene.data), cloth.grid, [c for c, _, _ in cloth.corner_vertices()],
                              cloth.params.size_m, folds)

    def _run_targeted(self, sim: CrumpleSimulation, rng: np.random.Generator, target: str
                      ) -> tuple[SimulationResult, ConfigurationState | None, list[dict]]:
        """Lay the towel down, then run recipes aimed at ``target`` until the settled state is in that
        class; the last try is kept whatever its class, and only its failure (not settled, sunk)
        rejects the configuration. Each retry re-plans from the laid-down state or, once a try
        has passed its recipe's waypoint (simgen.recipes), runs only the recipe's remaining
        steps from the waypoint's state, until ``crumple.waypoint_retries`` tries from it have
        missed (a waypoint state the rest of the recipe cannot finish from misses every time)."""
        result = sim.lay_down(rng)
        if not result.ok:
            return result, None, []
        start_meta, landed = result.start_pose, sim.snapshot()
        tries: list[dict] = []
        waypoint = recipe_waypoint(target)
        kept: dict | None = None      # the waypoint's snapshot, actions and folds, and the recipe's remaining steps
        last = self.crumple.class_retries.get(target, self.crumple.max_class_retries)
        for attempt in range(last + 1):
            resumed = kept   # the waypoint this try starts from; None: from the laid-down towel
            if resumed is not None:
                sim.restore(resumed["state"])
                steps = resumed["rest"]
            else:
                if attempt:
                    sim.restore(landed)
                steps = plan_recipe(rng, target, self.crumple.wrinkle_probability)
            folds = sum(name == "fold" for step in steps for name, _ in step) + (resumed["folds"] if resumed else 0)

            def worth_settling(folds: int = folds) -> bool:  # a try far off its class is re-planned unsettled
                return self._classify(sim.scene, folds).name == target

            def passed(folds_so_far: int) -> bool:
                return self._classify(sim.scene, folds_so_far).name == waypoint[1]

            result = sim.execute(rng, steps, None if attempt == last else worth_settling,
                                 waypoint=(waypoint[0], passed) if waypoint and resumed is None else None)
            result.start_pose = start_meta
            if resumed is not None:  # the actions and folds before the waypoint count too
                result.actions = resumed["actions"] + result.actions
                result.folds += resumed["folds"]
            elif result.waypoint is not None:
                kept = dict(result.waypoint, rest=steps[waypoint[0]:], misses=0)
            if not result.ok and attempt == last:
                return result, None, tries
            # a try abandoned or failed (not settled, sunk, unstable) before the last one is
            # re-planned from a saved state like a miss, instead of rejecting the configuration
            state = self._classify(sim.scene, result.folds) if result.ok else None
            tries.append(dict(reached=state.name if state else result.reason,
                              primitives=[m["primitive"] for m in result.actions], from_waypoint=resumed is not None))
            if state is not None and state.name == target:
                break
            if resumed is not None:
                resumed["misses"] += 1
                if resumed["misses"] >= self.crumple.waypoint_retries:
                    kept = None   # this waypoint keeps missing: re-plan from the laid-down towel
        return result, state, tries

    def _draw_scene(self, streams: dict[str, np.random.Generator]) -> tuple[SceneSpec, dict]:
        tc, rng = self.towel, streams["towel"]
        spacing = tc.grid_spacing_m
        grid = tuple(int(max(3, round(rng.uniform(*tc.side_range_m) / spacing) + 1)) for _ in range(2))
        size = ((grid[0] - 1) * spacing, (grid[1] - 1) * spacing)
        density = rng.uniform(*tc.areal_density_range_kg_m2)
        towel = TowelParams(
            model=tc.model, size_m=size, grid=grid, mass_kg=float(density * size[0] * size[1]),
            young_pa=float(np.exp(rng.uniform(*np.log(tc.young_range_pa)))), thickness_m=tc.thickness_m,
            poisson=tc.poisson, damping=tc.damping, yield_strain=float(rng.uniform(*tc.yield_range)),
            friction=float(rng.uniform(*tc.friction_range)), radius_m=tc.radius_m, selfcollide=tc.selfcollide,
            air_damping_per_s=tc.air_damping_per_s,
            element_thickness_m=tc.element_thickness_m, tendon_stiffness=tc.tendon_stiffness,
            tendon_damping=tc.tendon_damping)
        trng = streams["textures"]
        towel_family, towel_tex, towel_details = self.texture_source.towel_with_details(trng, towel.size_m)
        table_family, table_tex = self.texture_source.table(trng)
        repeat = float(trng.uniform(0.25, 0.8))
        tag = draw_towel_tag(trng, self.textures.tag_probability)
        clutter = draw_clutter(streams["clutter"], self.scene.clutter, self.texture_source)
        lights, light_meta = self._draw_lights(streams["lights"])
        # the camera stream: intrinsics here (the model's image size and fovy), the pose after settling
        intrinsics, camera_model = draw_intrinsics(streams["camera"], self.camera)
        sc = self.scene
        room = draw_room(streams["room"], sc.room, towel.size_m, self.texture_source) if sc.room.enabled else None
        physics = self.crumple.physics
        if tc.timestep_s is not None:
            physics = dataclasses.replace(physics, timestep_s=tc.timestep_s)
        if tc.contact_solref is not None:
            physics = dataclasses.replace(physics, contact_solref=tc.contact_solref)
        spec = SceneSpec(
            towel=towel, towel_texture=towel_tex, table_texture=table_tex, table_texture_repeat_m=repeat,
            table_half_size_m=room.table_half_size_m if room else sc.table_half_size_m,
            table_thickness_m=room.table_thickness_m if room else sc.table_thickness_m,
            table_centre_xy=room.table_centre_xy if room else (0.0, 0.0), room=room,
            table_friction=float(streams["towel"].uniform(*sc.table_friction_range)), clutter=clutter,
            lights=lights, ambient=light_meta["ambient"], headlight=light_meta["headlight"],
            intrinsics=intrinsics, physics=physics,
            shadow_size=self.render.shadow_size, multisamples=self.render.multisamples,
            towel_tag=tag, shadow_clip=self.render.shadow_clip or self.render.shadow_clip_range[1],
            shadow_scale=self.render.shadow_scale or self.render.shadow_scale_range[1])
        draws = dict(towel=towel.as_meta(), textures=dict(split=self.textures.split, towel=towel_family,
                                                          table=table_family, table_repeat_m=repeat,
                                                          towel_details=towel_details,
                                                          towel_tag=tag.as_meta() if tag else None),
                     lights=light_meta, clutter=[o.as_meta() for o in clutter],
                     camera=dict(intrinsics=intrinsics.as_meta(), draw=camera_model),
                     scene=room.meta if room else plain_table_meta(sc.table_half_size_m, sc.table_thickness_m))
        return spec, draws

    def _draw_lights(self, rng: np.random.Generator) -> tuple[list[LightParams], dict]:
        """The lighting style, then its lights (``lights.style_weights``; see LightsConfig)."""
        c = self.lights
        names = sorted(n for n, w in c.style_weights.items() if w > 0)
        if len(names) == 1:  # nothing drawn: a single style keeps the stream as it was before styles
            style = names[0]
        else:
            weights = np.array([c.style_weights[n] for n in names])
            style = names[int(rng.choice(len(names), p=weights / weights.sum()))]
        lights, ambient, headlight = {"sun": self._sun_lights, "soft": self._soft_lights,
                                      "lamps": self._lamp_lights}[style](rng)
        meta = dict(style=style, ambient=ambient, headlight=headlight, lights=[lt.as_meta() for lt in lights])
        return lights, meta

    def _light(self, kind: str, kelvin: float, diffuse: float, zenith_deg: float, azimuth_rad: float,
               cutoff_deg: float, castshadow: bool) -> LightParams:
        """A light ``height_m`` above the table, aimed at the towel centre from ``zenith``/``azimuth``."""
        zen = np.radians(zenith_deg)
        direction = -np.array([np.sin(zen) * np.cos(azimuth_rad), np.sin(zen) * np.sin(azimuth_rad), np.cos(zen)])
        offset = -direction[:2] / -direction[2] * self.lights.height_m
        return LightParams(kind=kind, kelvin=float(kelvin), colour=tuple(kelvin_to_rgb(kelvin).tolist()),
                           diffuse=float(diffuse), direction=tuple(direction.tolist()),
                           offset_xy=(float(offset[0]), float(offset[1])), height_m=self.lights.height_m,
                           cutoff_deg=float(cutoff_deg), castshadow=bool(castshadow and self.lights.shadows))

    def _lamp_lights(self, rng: np.random.Generator) -> tuple[list[LightParams], float, float]:
        """1-3 directional or spot lamps of random colour (the draw order of the original lights)."""
        c = self.lights.lamps
        lights = []
        for i in range(rng.integers(c.count_range[0], c.count_range[1] + 1)):
            kind = "spot" if rng.random() < c.spot_probability else "directional"
            kelvin = float(rng.uniform(*c.kelvin_range))
            zenith, azimuth = rng.uniform(0, c.zenith_max_deg), rng.uniform(0, 2 * np.pi)
            diffuse = float(rng.uniform(*c.diffuse_range)) * (1.0 if i == 0 else rng.uniform(0.3, 0.6))
            lights.append(self._light(kind, kelvin, diffuse, zenith, azimuth, rng.uniform(*c.spot_cutoff_range_deg),
                                      True))
        return lights, float(rng.uniform(*c.ambient_range)), float(rng.uniform(*c.headlight_range))

    def _sun_lights(self, rng: np.random.Generator) -> tuple[list[LightParams], float, float]:
        """One strong directional sun with shadows, and a weak shadowless sky fill from overhead."""
        c = self.lights.sun
        sun = self._light("directional", rng.uniform(*c.kelvin_range), rng.uniform(*c.diffuse_range),
                          rng.uniform(*c.zenith_range_deg), rng.uniform(0, 2 * np.pi), 45.0, True)
        lights = [sun]
        sky = float(rng.uniform(*c.sky_range))
        if sky > 0:
            lights.append(self._light("directional", c.sky_kelvin, sky, 0.0, 0.0, 45.0, False))
        return lights, _scene_ambient(rng.uniform(*c.ambient_range), lights), float(rng.uniform(*c.headlight_range))

    def _soft_lights(self, rng: np.random.Generator) -> tuple[list[LightParams], float, float]:
        """Several weaker directional lights from near the zenith; the strongest few cast shadows."""
        c = self.lights.soft
        count = int(rng.integers(c.count_range[0], c.count_range[1] + 1))
        shares = rng.dirichlet(np.full(count, 4.0)) * rng.uniform(*c.diffuse_total_range)
        kelvin = float(rng.uniform(*c.kelvin_range))  # one kind of fitting per room
        shadowed = set(np.argsort(-shares)[:c.shadow_count].tolist())
        lights = [self._light("directional", kelvin * rng.uniform(0.97, 1.03), share,
                              rng.uniform(0, c.zenith_max_deg), rng.uniform(0, 2 * np.pi), 45.0, i in shadowed)
                  for i, share in enumerate(shares)]
        return lights, _scene_ambient(rng.uniform(*c.ambient_range), lights), float(rng.uniform(*c.headlight_range))

    def _camera_tags(self, draw: dict) -> dict[str, str]:
        """Manifest tags of the camera draw: aspect ratio and how large the towel is in the frame."""
        fraction = draw.get("towel_width_fraction", 0.0)
        scale = "small" if fraction < 0.2 else "medium" if fraction < 0.4 else "large"
        return dict(camera_aspect=draw["aspect"], towel_scale=scale)

    def _tags(self, meta: dict, mode: str) -> dict[str, str]:
        tex = meta["textures"]
        clutter = "yes" if meta["clutter"] else "no"
        lights = meta["lights"]["lights"]
        lighting = f"{len(lights)}x" + "+".join(sorted({lt['kind'] for lt in lights}))
        configuration = meta.get("configuration", {}).get("class", "unknown")
        tags = dict(cloth=tex["towel"], background=tex["table"], configuration=configuration, clutter=clutter,
                    lighting=lighting, cloth_model=self.towel.model, towel_texture=tex["towel"],
                    table_texture=tex["table"], crumple_mode=mode, texture_split=tex["split"],
                    light_style=meta["lights"]["style"])
        # hard_negatives: the drawn count here; generate() replaces it with the placed count
        scene = meta["scene"]
        tags.update(room="yes" if scene["room"] else "no", hard_negatives=str(len(scene["hard_negatives"])))
        return tags


def _scene_ambient(total: float, lights: list[LightParams]) -> float:
    """The scene's ambient level that gives ``total`` ambient light in all.

    simgen.scene gives the headlight this ambient and every light 0.3 of it, so a style with
    five lights would otherwise get 2.5x the ambient it drew; the sun and soft styles state
    the total (the lamps keep the original per-scene value, so ``lights=lamps`` is unchanged).
    """
    return float(total) / (1.0 + 0.3 * len(lights))
