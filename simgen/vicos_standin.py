"""``python -m simgen.vicos_standin out=DIR [n_per_folder=N]``: a simgen set in the ViCoS layout.

A stand-in for a user's real data, NOT the ViCoS Towel Dataset: synthetic towels written
exactly the way the real download is laid out, so every tool that reads ViCoS (the reader,
the validator, the shipped splits, ``make reproduce-table2``) runs on it unchanged.

* Folders ``bg=<background>/cloth=<cloth>/`` with ViCoS's names (``backgrounds`` x
  ``cloths``, all 5 x 10 by default), so conf/split/train|test|novel_* select as they do
  on the real data. Each name is one fixed texture drawn from the held-out texture bins
  (``textures.split=test``; pretraining uses the ``train`` bins): a cloth's towel texture,
  size and physical parameters are drawn once from a stream seeded by (seed, cloth name),
  so it looks the same on every background and in every image; a background's table
  cover and its tiling period likewise from (seed, background name). The family of each
  name is set in conf/vicos_standin.yaml (``cloth_textures``, ``background_textures``).
* Image ``j`` of folder ``k`` is simgen sample ``i = j * F + k`` (``F`` folders), aimed at
  ViCoS configuration class ``(j + k) % 10`` (paper order,
  :data:`dataset_contract.configurations.CONFIGURATION_CLASSES`), so classes come out
  balanced as in ViCoS. Its file name records what was reached, not what was aimed at:
  ``image_<j>_view<V>_ls<L>_camera0.jpg`` with ``V // 2`` the class index of the settled
  towel and ``V`` odd when clutter was placed; a sample that settles in none of the
  aimed-at classes is rejected before it is rendered and simulated again (simgen's
  ``crumple.reject_missed_class``, rejection ``class_missed``). ``L`` indexes the
  light draw (:func:`lighting_index`).
* The Kinect V2 frame (``camera=kinect_v2``) at ``short_side`` (455x256 by default), depth
  ``.npy`` in millimetres, one ``annotations.json`` per background keyed
  ``cloth=<cloth>/rgb/<name>.jpg`` as in the download; no manifest or metadata in the tree.

The samples are made by simgen's runner (:func:`simgen.runner.generate_dataset`) into
``work_dir`` (default ``<out>.simgen``, simgen's own layout: metadata, rejection records,
manifest), which makes the run resumable and shardable exactly like ``python -m simgen``;
the ViCoS tree is then laid out from it with hard links (copies where links fail) and
rebuilt on every run. See docs/standin.md.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import logging
import os
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import hydra
import numpy as np
from omegaconf import DictConfig

from dataset_contract.cli import reports, run_app
from dataset_contract.configurations import CONFIGURATION_CLASSES, check_class_weights
from dataset_contract.io import atomic_write_json
from dataset_contract.reader import ANNOTATIONS_FILE, read_json
from dataset_contract.resources import config_path
from dataset_contract.writer import completed_meta_files, sample_paths
from simgen.config import ConfigError, TowelConfig
from simgen.outcome import SampleOutcome
from simgen.sampler import TowelSampler
from simgen.textures import TextureSource

log = logging.getLogger(__name__)

#: The ViCoS Towel Dataset's names (REFERENCE.md section 1).
VICOS_BACKGROUNDS = ("festive_tablecloth", "green_checkered", "white_desk", "poster", "red_tablecloth")
VICOS_CLOTHS = ("big_towel", "small_towel", "checkered_rag_big", "checkered_rag_medium", "checkered_rag_small",
                "cotton_napkin", "linen_rag", "towel_rag", "waffle_rag", "waffle_rag_stripes")
#: The config groups handed to the sampler (conf/vicos_standin.yaml composes simgen's).
SAMPLER_GROUPS = ("towel", "scene", "crumple", "lights", "textures", "camera", "render")
#: Lighting index L of the file name: sun high (0) or low (1, zenith >= 37.5 deg); soft with
#: 3, 4, 5+ lights (2, 3, 4); lamps with 1, 2, 3+ lights (5, 6, 7). Eight, as in ViCoS.
SUN_LOW_ZENITH_DEG = 37.5


def name_seed(seed: int, role: str, name: str) -> np.random.SeedSequence:
    """A seed that depends only on the run seed and one name (stable across Python runs)."""
    digest = hashlib.sha256(f"{role}:{name}".encode()).digest()
    return np.random.SeedSequence([int(seed), *np.frombuffer(digest[:16], dtype=np.uint32).tolist()])


def lighting_index(lights_meta: dict[str, Any]) -> int:
    """The ViCoS-style lighting index (0-7) of a sample's light draw (``meta['lights']``)."""
    style, lights = lights_meta["style"], lights_meta["lights"]
    if style == "sun":
        zenith = float(np.degrees(np.arccos(np.clip(-lights[0]["direction"][2], -1.0, 1.0))))
        return 0 if zenith < SUN_LOW_ZENITH_DEG else 1
    if style == "soft":
        return 2 + int(np.clip(len(lights) - 3, 0, 2))
    return 5 + int(np.clip(len(lights) - 1, 0, 2))


def image_stem(image: int, view: int, lighting: int) -> str:
    """``image_<n>_view<V>_ls<L>_camera0``, the real dataset's file stem."""
    return f"image_{image:04d}_view{view}_ls{lighting}_camera0"


class _FolderTextures:
    """The sampler's TextureSource with the towel and table textures of one folder fixed:
    drawn from streams seeded by the cloth and background names, not by the sample."""

    def __init__(self, base: TextureSource, towel: TextureSource, table: TextureSource,
                 towel_seed: np.random.SeedSequence, table_seed: np.random.SeedSequence) -> None:
        self._base, self._towel, self._table = base, towel, table
        self._towel_seed, self._table_seed = towel_seed, table_seed

    def towel_with_details(self, rng: np.random.Generator, size_m=None):
        return self._towel.towel_with_details(np.random.default_rng(self._towel_seed), size_m)

    def table(self, rng: np.random.Generator):
        return self._table.table(np.random.default_rng(self._table_seed))

    def __getattr__(self, name: str) -> Any:  # clutter, floor, wall, paper, book: per sample, as in simgen
        return getattr(self._base, name)


class StandinSampler(TowelSampler):
    """A :class:`TowelSampler` whose sample ``i`` is image ``i // F`` of folder ``i % F``.

    ``folders``: the (background, cloth) pairs, in order. ``cloth_textures``: cloth name ->
    ``{family, side_range_m}`` (towel texture family, towel side range in metres).
    ``background_textures``: background name -> table texture family. The other arguments
    are simgen's config groups (see :class:`TowelSampler`).
    """

    def __init__(self, folders: Sequence[Sequence[str]], cloth_textures: dict[str, Any],
                 background_textures: dict[str, str], **groups: Any) -> None:
        super().__init__(**groups)
        # The file name encodes the class reached, so a towel that settles in none of the aimed-at
        # classes is rejected (class_missed) before it is rendered, and simulated again.
        self.crumple = dataclasses.replace(self.crumple, reject_missed_class=True)
        self.folders = [(str(bg), str(cloth)) for bg, cloth in folders]
        if not self.folders:
            raise ConfigError("config keys 'backgrounds' and 'cloths' must name at least one folder")
        cloth_textures = {str(k): dict(v) for k, v in dict(cloth_textures).items()}
        background_textures = {str(k): str(v) for k, v in dict(background_textures).items()}
        self._base_towel, self._base_textures = self.towel, self.texture_source
        self._towels: dict[str, TowelConfig] = {}
        self._towel_sources: dict[str, TextureSource] = {}
        self._table_sources: dict[str, TextureSource] = {}
        for bg, cloth in self.folders:
            if cloth not in cloth_textures:
                raise ConfigError(f"config key 'cloth_textures.{cloth}' is missing: every cloth needs a texture")
            if bg not in background_textures:
                raise ConfigError(f"config key 'background_textures.{bg}' is missing: every background needs a "
                                  "texture")
            spec = cloth_textures[cloth]
            unknown = set(spec) - {"family", "side_range_m"}
            if unknown or "family" not in spec:
                raise ConfigError(f"config key 'cloth_textures.{cloth}' must hold family and optionally "
                                  f"side_range_m, got {sorted(spec)}")
            side = tuple(float(v) for v in spec.get("side_range_m") or self._base_towel.side_range_m)
            if len(side) != 2 or not 2 * self._base_towel.grid_spacing_m <= side[0] <= side[1]:
                raise ConfigError(f"config key 'cloth_textures.{cloth}.side_range_m' must be [low, high] with "
                                  f"{2 * self._base_towel.grid_spacing_m} <= low <= high, got {list(side)}")
            self._towels[cloth] = dataclasses.replace(self._base_towel, side_range_m=side)
            self._towel_sources[cloth] = TextureSource.from_config(
                dataclasses.replace(self.textures, towel_families={str(spec["family"]): 1.0}))
            self._table_sources[bg] = TextureSource.from_config(
                dataclasses.replace(self.textures, table_families={background_textures[bg]: 1.0}))
        try:
            weights = check_class_weights(self.crumple.target_classes, "crumple.target_classes")
        except ValueError as err:
            raise ConfigError(str(err)) from None
        self._classes = [c for c in CONFIGURATION_CLASSES if weights.get(c, 0.0) > 0]

    def place(self, index: int) -> tuple[int, int]:
        """(folder number, image number in that folder) of sample ``index``."""
        return index % len(self.folders), index // len(self.folders)

    def folder(self, index: int) -> tuple[str, str]:
        return self.folders[self.place(index)[0]]

    def streams(self, seed: int, index: int, attempt: int = 0) -> dict[str, np.random.Generator]:
        """simgen's streams, with the towel's (size, physics) fixed by the cloth name and the
        texture stream's own draws (the table's tiling period) by the background name."""
        streams = TowelSampler.streams(seed, index, attempt)
        bg, cloth = self.folder(index)
        streams["towel"] = np.random.default_rng(name_seed(seed, "towel", cloth))
        streams["textures"] = np.random.default_rng(name_seed(seed, "table", bg))
        return streams

    def target_class(self, seed: int, index: int) -> str:
        """Class ``(j + k) % 10`` for image j of folder k (among the classes with weight > 0)."""
        k, j = self.place(index)
        return self._classes[(j + k) % len(self._classes)]

    def generate(self, seed: int, index: int, attempt: int = 0) -> SampleOutcome:
        bg, cloth = self.folder(index)
        self.towel = self._towels[cloth]
        self.texture_source = _FolderTextures(self._base_textures, self._towel_sources[cloth],
                                              self._table_sources[bg], name_seed(seed, "towel_texture", cloth),
                                              name_seed(seed, "table_texture", bg))
        try:
            out = super().generate(seed, index, attempt)
        finally:
            self.towel, self.texture_source = self._base_towel, self._base_textures
        if not out.accepted:
            return out
        reached = out.meta["configuration"]["class"]   # one of the aimed-at classes (reject_missed_class)
        k, j = self.place(index)
        view = 2 * CONFIGURATION_CLASSES.index(reached) + (1 if out.meta.get("clutter") else 0)
        lighting = lighting_index(out.meta["lights"])
        out.meta["vicos"] = dict(background=bg, cloth=cloth, folder=f"bg={bg}/cloth={cloth}", image=j, view=view,
                                 lighting=lighting, configuration=reached, stem=image_stem(j, view, lighting))
        out.meta["tags"].update(cloth=cloth, background=bg, configuration=reached)
        return out


def _link(source: Path, target: Path) -> None:
    """``target`` as a hard link to ``source`` (a copy where linking fails), replaced atomically."""
    if target.exists() and os.path.samefile(source, target):
        return
    target.parent.mkdir(parents=True, exist_ok=True)
    temp = target.with_name(f".{target.name}.link.tmp")
    with contextlib.suppress(FileNotFoundError):
        temp.unlink()
    try:
        os.link(source, temp)
    except OSError:
        shutil.copyfile(source, temp)
    os.replace(temp, target)


def lay_out(work: str | Path, out: str | Path, masks: bool = False) -> int:
    """Write the ViCoS tree at ``out`` from the finished samples in ``work``; returns the count.

    Images and depth (and towel masks with ``masks``) are linked under
    ``bg=<bg>/cloth=<cloth>/{rgb,depth,mask}/<stem>``; each background gets its
    annotations.json, keyed relative to its folder as in the real download.
    """
    work, out = Path(work), Path(out)
    per_background: dict[str, dict[str, Any]] = {}
    for meta_file in completed_meta_files(work):
        meta = read_json(meta_file)
        vicos = meta.get("vicos")
        if not vicos:
            continue
        source = sample_paths(work, meta_file.stem)
        target = sample_paths(out, vicos["stem"], folder=vicos["folder"])
        _link(source["rgb"], target["rgb"])
        _link(source["depth"], target["depth"])
        if masks:
            _link(source["mask"], target["mask"])
        key = target["rgb"].relative_to(out / f"bg={vicos['background']}").as_posix()
        per_background.setdefault(vicos["background"], {})[key] = {"points": meta["points"]}
    for bg, entries in per_background.items():
        atomic_write_json(out / f"bg={bg}" / ANNOTATIONS_FILE, dict(sorted(entries.items())), indent=None)
    return sum(len(v) for v in per_background.values())


def sampler_node(cfg: Any) -> dict[str, Any]:
    """The picklable ``_target_`` node the runner and its workers build the sampler from."""
    from omegaconf import OmegaConf

    resolved = OmegaConf.to_container(cfg, resolve=True, throw_on_missing=True)
    backgrounds, cloths = [str(b) for b in resolved["backgrounds"]], [str(c) for c in resolved["cloths"]]
    for key, names in (("backgrounds", backgrounds), ("cloths", cloths)):
        if not names or len(set(names)) != len(names):
            raise ConfigError(f"config key '{key}' must list distinct names, got {names}")
    node = {"_target_": f"{__name__}.StandinSampler", "_convert_": "all",
            **{group: resolved[group] for group in SAMPLER_GROUPS},
            "folders": [[bg, cloth] for bg in backgrounds for cloth in cloths],
            "cloth_textures": {c: resolved["cloth_textures"].get(c) for c in cloths if c in resolved["cloth_textures"]},
            "background_textures": {b: resolved["background_textures"][b] for b in backgrounds
                                    if b in resolved["background_textures"]}}
    return node


def run(cfg: Any) -> dict[str, Any]:
    """Entry of ``python -m simgen.vicos_standin``: check, generate (resumable), lay out."""
    from hydra.utils import to_absolute_path
    from omegaconf import OmegaConf

    from simgen.dataset_index import check_compatible
    from simgen.runner import check_run_config, generate_dataset
    from simgen.version import GENERATOR_VERSION

    out, work = Path(to_absolute_path(str(cfg.out))), Path(to_absolute_path(str(cfg.work_dir)))
    if out == work or out in work.parents or work in out.parents:
        raise ConfigError(f"work_dir={work} and out={out} must be separate folders (the ViCoS tree must hold "
                          "nothing but the dataset)")
    n_per_folder = cfg.n_per_folder
    if isinstance(n_per_folder, bool) or not isinstance(n_per_folder, int) or n_per_folder < 1:
        raise ConfigError(f"config key 'n_per_folder' must be an integer >= 1, got {n_per_folder!r}")
    node = sampler_node(cfg)
    n = len(node["folders"]) * n_per_folder
    run_cfg = {**OmegaConf.to_container(cfg, resolve=True), "n": n, "start": 0, "shard": 0, "num_shards": 1}
    check_run_config(run_cfg, work)
    check_run_config(run_cfg, out)  # out: not a file, writable
    StandinSampler(**{k: v for k, v in node.items() if not k.startswith("_")}).close()  # every key, before writing
    try:  # the runner refuses this too, but as a ValueError; here it is one line naming the keys
        check_compatible(work, {"seed": int(cfg.seed), "sampler": node})
    except ValueError as err:
        raise ConfigError(str(err)) from None
    manifest_base = {"generator": "simgen.vicos_standin", "generator_version": GENERATOR_VERSION,
                     "config": OmegaConf.to_container(cfg, resolve=True), "vicos_tree": str(out),
                     "texture_split": {"textures": node["textures"]}}
    summary = generate_dataset(node, work, seed=int(cfg.seed), indices=list(range(n)), workers=int(cfg.workers),
                               max_attempts=int(cfg.max_attempts), index_every_s=float(cfg.index_every_s),
                               progress=bool(cfg.progress), manifest_base=manifest_base)
    count = lay_out(work, out, masks=bool(cfg.masks))
    log.info("ViCoS-layout stand-in at %s: %d images in %d folders (%d per folder planned; simgen run in %s)",
             out, count, len(node["folders"]), n_per_folder, work)
    return {**summary, "images": count, "out": str(out), "work_dir": str(work)}


@hydra.main(version_base="1.3", config_path=config_path(), config_name="vicos_standin")
@reports("simgen.vicos_standin", ConfigError)
def main(cfg: DictConfig) -> None:
    run(cfg)


def cli() -> None:
    """``python -m simgen.vicos_standin`` and its console script (pyproject.toml [project.scripts])."""
    run_app("simgen.vicos_standin", main)


if __name__ == "__main__":
    cli()
