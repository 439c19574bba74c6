"""warp-pd: bond-based peridynamics of sea ice against offshore structures, on NVIDIA Warp.

The Python API (warp_pd/api.py): `load` a scenario with changed fields, `run` it on a
device, `open_run` a finished run; each returns or reads the files a run writes.
"""

__version__ = "0.1.0"

from .api import builtin_names, load, open_run, run  # noqa: E402

__all__ = ["__version__", "load", "run", "open_run", "builtin_names"]
