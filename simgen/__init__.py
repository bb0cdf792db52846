"""simgen: a headless MuJoCo towel simulator that labels visible corners and approach angles.

The public entry point is :class:`simgen.sampler.TowelSampler`; see docs/simgen.md.
"""

from simgen.version import GENERATOR_VERSION

__all__ = ["GENERATOR_VERSION"]
