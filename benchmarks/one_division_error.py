"""How far the bond forces' one-reciprocal form (CUDA's, kernels/bonds.py: divides_once) moves the
accelerations of tests/test_one_division.py's strained block: the RMS difference between the two
forms and each one's RMS error against float64, for the explicit layout, the stencil from
positions and the stencil from its reference table. Run from the repository root, with the test
extras installed:

    python benchmarks/one_division_error.py [--device cpu]
"""
import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import numpy as np  # noqa: E402

import warp_pd.kernels.bonds as bonds  # noqa: E402
from tests.strained_block import strained_block_accelerations  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--device", default="cpu")
args = ap.parse_args()


def block(precision, one_division, layout, references):
    bonds.divides_once = lambda model: one_division
    bonds.takes_reference_table = lambda model: references and model.stencil is not None
    return strained_block_accelerations(args.device, {"precision": precision, "bond_evaluation": "directed",
                                                      "bond_layout": layout})


def rms(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)))


print(f"{'layout':<22}{'rms(one - two) / rms(two - f64)':>34}{'rms(one - f64) / rms(two - f64)':>34}")
for layout, references in (("explicit", False), ("stencil", False), ("stencil", True)):
    exact, two, one = (block("float64", False, layout, references), block("float32", False, layout, references),
                       block("float32", True, layout, references))
    name = f"{layout}{', table' if references else ''}"
    print(f"{name:<22}{rms(one, two) / rms(two, exact):>34.6f}{rms(one, exact) / rms(two, exact):>34.6f}")
