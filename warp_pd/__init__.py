"""warp-pd: bond-based peridynamics of sea ice against offshore structures, on NVIDIA Warp."""

__version__ = "0.1.0"
