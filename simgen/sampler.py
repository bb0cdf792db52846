"""TowelSampler: one labelled synthetic sample per (seed, index, attempt).

The sample is a pure function of (seed, index, attempt) and the config: all randomness
comes from ``np.random.SeedSequence([seed, index, attempt])``, split into independent
child streams per concern (towel, textures, clutter, lights, crumpling, camera, sensor
effects), so changing, say, the light count does not change the towel's trajectory.
Expensive resources (the GL context per resolution) live as long as the sampler.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import mujoco
import numpy as np

from simgen.camera import CameraPose, Intrinsics, sample_pose
from simgen.cloth import CLOTH_MODELS, TowelParams
from simgen.clutter import draw_clutter, place_clutter
from simgen.colour import kelvin_to_rgb
from simgen.config import (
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
from simgen.crumple import CRUMPLE_MODES
from simgen.effects import DEPTH_NOISE_MODELS, apply_camera_effects, kinect_v2_depth
from simgen.labels import CornerLabel, label_corners, visible_points
from simgen.outcome import SampleOutcome
from simgen.physics import CrumpleSimulation
from simgen.render import OffscreenRenderer
from simgen.scene import CLUTTER_KINDS, TOWEL_INSTANCE, LightParams, Scene, SceneSpec, build_scene
from simgen.textures import SPLITS, TABLE_FAMILIES, TOWEL_FAMILIES, TextureSource
from simgen.towel_tag import draw_towel_tag
from simgen.version import GENERATOR_VERSION

_STREAMS = ("towel", "textures", "clutter", "lights", "crumple", "camera", "effects", "placement")


class TowelSampler:
    """Generates labelled towel samples; build it with hydra.utils.instantiate(cfg.sampler).

    Every argument is one config group as a mapping (or the matching dataclass); unknown
    keys raise :class:`simgen.config.ConfigError` naming the key.
    """

    def __init__(self, towel: Any = None, scene: Any = None, crumple: Any = None, lights: Any = None,
                 textures: Any = None, camera: Any = None, render: Any = None,
                 yaw_range_deg: tuple[float, float] = (0.0, 360.0)) -> None:
        self.towel = parse_section(TowelConfig, towel, "towel")
        self.scene = parse_section(SceneConfig, scene, "scene")
        self.crumple = parse_section(CrumpleConfig, crumple, "crumple")
        self.lights = parse_section(LightsConfig, lights, "lights")
        self.textures = parse_section(TexturesConfig, textures, "textures")
        self.camera = parse_section(CameraConfig, camera, "camera")
        self.render = parse_section(RenderConfig, render, "render")
        self.yaw_range_deg = tuple(float(v) for v in yaw_range_deg)
        self._validate()
        self.intrinsics = Intrinsics.create(self.camera.width, self.camera.height, self.camera.fx, self.camera.fy,
                                            self.camera.cx, self.camera.cy)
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
        """One attempt at sample ``index``; rejected attempts carry a reason, never raise."""
        streams = self.streams(seed, index, attempt)
        timing = dict(build=0.0, simulate=0.0, render=0.0, label=0.0)
        meta: dict[str, Any] = dict(seed=int(seed), index=int(index), attempt=int(attempt),
                                    generator_version=GENERATOR_VERSION)
        clock = time.process_time()

        def lap(key: str) -> None:
            nonlocal clock
            now = time.process_time()
            timing[key] += now - clock
            clock = now

        scene_spec, draws = self._draw_scene(streams)
        meta.update(draws)
        scene = build_scene(scene_spec)
        lap("build")

        mode_names = sorted(self.crumple.mode_weights)
        weights = np.array([self.crumple.mode_weights[n] for n in mode_names])
        mode = mode_names[streams["crumple"].choice(len(mode_names), p=weights / weights.sum())]
        sim = CrumpleSimulation(scene, self.crumple, self.yaw_range_deg)
        result = sim.run(streams["crumple"], mode)
        meta["crumple"] = dict(mode=mode, actions=result.actions, start=result.start_pose, folds=result.folds,
                               steps=result.steps, sim_time_s=result.sim_time_s)
        meta["tags"] = self._tags(meta, mode)
        if not result.ok:
            lap("simulate")
            return SampleOutcome.rejected(result.reason, meta, timing)
        if scene_spec.clutter:
            meta["clutter"] = place_clutter(streams["placement"], scene, self.scene.clutter.on_corner_fraction)
            t_placed = float(scene.data.time)
            reason = sim.settle_clutter()
            # only simulated quantities here: meta must be a pure function of (seed, index, attempt)
            meta["crumple"].update(steps=sim.steps, sim_time_s=float(scene.data.time),
                                   clutter_phase_s=float(scene.data.time) - t_placed)
            if reason is not None:
                lap("simulate")
                return SampleOutcome.rejected(reason, meta, timing)
        lap("simulate")

        pos = scene.cloth.positions(scene.data)
        c = self.camera
        pose, draw = sample_pose(streams["camera"], np.r_[pos[:, :2].mean(0), 0.0], c.distance_range_m,
                                 c.elevation_range_deg, c.azimuth_range_deg, c.target_jitter_m)
        rgb, depth, instance = self.render_view(scene, pose)
        meta["camera"] = dict(intrinsics=self.intrinsics.as_meta(), pose=pose.as_meta(), draw=draw)
        lap("render")
        towel_mask = instance == TOWEL_INSTANCE
        if int(towel_mask.sum()) < self.render.min_towel_pixels:
            return SampleOutcome.rejected("no_towel_in_view", meta, timing)

        labels = self.label(scene, pose, depth, instance)
        points = visible_points(labels)
        meta["corners"] = [lb.as_meta() for lb in labels]
        meta["num_visible_corners"] = int(len(points))
        meta["towel_pixels"] = int(towel_mask.sum())
        meta["tags"]["visible_corners"] = str(len(points))
        lap("label")

        rgb_out, effects = apply_camera_effects(rgb, streams["effects"], self.render.effects)
        depth_out = kinect_v2_depth(depth, streams["effects"]) if self.render.depth_noise == "kinect_v2" else depth
        meta["sensor"] = dict(camera_effects=effects, depth_noise=self.render.depth_noise)
        lap("render")
        return SampleOutcome(accepted=True, rgb=rgb_out, depth_m=depth_out, towel_mask=towel_mask,
                             instance_mask=instance, points=points, meta=meta, timing=timing)

    def close(self) -> None:
        for r in self._renderers.values():
            r.close()
        self._renderers.clear()

    def __enter__(self) -> TowelSampler:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ pieces
    def renderer(self) -> OffscreenRenderer:
        key = (self.intrinsics.width, self.intrinsics.height)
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
        scene.set_lights(scene.cloth.positions(scene.data)[:, :2].mean(0))
        mujoco.mj_forward(scene.model, scene.data)
        return self.renderer().render(scene)

    def label(self, scene: Scene, pose: CameraPose, depth: np.ndarray, instance: np.ndarray) -> list[CornerLabel]:
        """Corner labels of the scene's current state seen from ``pose`` (clean depth and instances)."""
        return label_corners(scene, self.intrinsics, pose, depth, instance, self.render.visibility_depth_tolerance_m,
                             self.render.visibility_pixel_radius)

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
        sc = self.scene
        physics = self.crumple.physics
        if tc.timestep_s is not None:
            physics = dataclasses.replace(physics, timestep_s=tc.timestep_s)
        if tc.contact_solref is not None:
            physics = dataclasses.replace(physics, contact_solref=tc.contact_solref)
        spec = SceneSpec(
            towel=towel, towel_texture=towel_tex, table_texture=table_tex, table_texture_repeat_m=repeat,
            table_half_size_m=sc.table_half_size_m, table_thickness_m=sc.table_thickness_m,
            table_friction=float(streams["towel"].uniform(*sc.table_friction_range)), clutter=clutter,
            lights=lights, ambient=light_meta["ambient"], headlight=light_meta["headlight"],
            intrinsics=self.intrinsics, physics=physics,
            shadow_size=self.render.shadow_size, multisamples=self.render.multisamples,
            towel_tag=tag, shadow_clip=self.render.shadow_clip)
        draws = dict(towel=towel.as_meta(), textures=dict(split=self.textures.split, towel=towel_family,
                                                          table=table_family, table_repeat_m=repeat,
                                                          towel_details=towel_details,
                                                          towel_tag=tag.as_meta() if tag else None),
                     lights=light_meta, clutter=[o.as_meta() for o in clutter])
        return spec, draws

    def _draw_lights(self, rng: np.random.Generator) -> tuple[list[LightParams], dict]:
        c = self.lights
        lights = []
        for i in range(rng.integers(c.count_range[0], c.count_range[1] + 1)):
            kind = "spot" if rng.random() < c.spot_probability else "directional"
            kelvin = float(rng.uniform(*c.kelvin_range))
            zen, az = np.radians(rng.uniform(0, c.zenith_max_deg)), rng.uniform(0, 2 * np.pi)
            direction = -np.array([np.sin(zen) * np.cos(az), np.sin(zen) * np.sin(az), np.cos(zen)])
            offset = -direction[:2] / -direction[2] * c.height_m
            diffuse = float(rng.uniform(*c.diffuse_range)) * (1.0 if i == 0 else rng.uniform(0.3, 0.6))
            lights.append(LightParams(kind=kind, kelvin=kelvin, colour=tuple(kelvin_to_rgb(kelvin).tolist()),
                                      diffuse=diffuse, direction=tuple(direction.tolist()),
                                      offset_xy=(float(offset[0]), float(offset[1])), height_m=c.height_m,
                                      cutoff_deg=float(rng.uniform(*c.spot_cutoff_range_deg)),
                                      castshadow=c.shadows))
        meta = dict(ambient=float(rng.uniform(*c.ambient_range)), headlight=float(rng.uniform(*c.headlight_range)),
                    lights=[lt.as_meta() for lt in lights])
        return lights, meta

    def _tags(self, meta: dict, mode: str) -> dict[str, str]:
        tex = meta["textures"]
        clutter = "yes" if meta["clutter"] else "no"
        lights = meta["lights"]["lights"]
        lighting = f"{len(lights)}x" + "+".join(sorted({lt['kind'] for lt in lights}))
        return dict(cloth=tex["towel"], background=tex["table"], configuration=mode, clutter=clutter,
                    lighting=lighting, cloth_model=self.towel.model, towel_texture=tex["towel"],
                    table_texture=tex["table"], crumple_mode=mode, texture_split=tex["split"])
