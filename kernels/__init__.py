"""Warp kernels of warp-pd, each paired with a typed launcher.

Kernels take arrays and scalars only; launchers take a Model and a State and pass
`device=model.device`. Kernel variants are specialised at build time with `wp.static`,
so a scene that has no plasticity or no damage compiles neither branch.
"""
