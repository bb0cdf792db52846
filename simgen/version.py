"""The generator's version, written into every sample's metadata.

Bump it whenever a change alters the samples produced for a given (seed, index, config),
so datasets made by different generator versions can be told apart.
"""

GENERATOR_VERSION = "simgen-2.6.0"
