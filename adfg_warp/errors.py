"""Exception types of adfg-warp: one per domain, each message says what was wrong and how to fix it."""


class AdfgError(Exception):
    """Base class of every error adfg-warp raises on bad input; the CLI prints it as one line and exits 2."""


class ConfigError(AdfgError):
    """A YAML config file or a command-line override is malformed."""


class HandSpecError(AdfgError):
    """A hand description (YAML spec, URDF or MJCF) is malformed or inconsistent."""


class AssetError(AdfgError):
    """An object mesh or its part labels cannot be used."""


class KernelInputError(AdfgError):
    """Arrays handed to the kernel API have the wrong shape, dtype, device or content."""


class DatasetError(AdfgError):
    """An HDF5 dataset is missing, malformed or incompatible with the requested operation."""


class SimulationError(AdfgError):
    """The physics validation cannot be set up or produced non-finite state."""
