"""Shared fixtures: every device test runs on `cpu`, and on `cuda:0` where one is present."""

import copy
import os

import pytest
import warp as wp

from warp_pd.config import Scenario
from warp_pd.warp_start import quiet_warp
from warp_pd.schema import parse

quiet_warp()
wp.init()
# WARP_PD_TEST_DEVICES (comma-separated) narrows the set, e.g. on a node whose Warp build has
# no CPU compiler.
DEVICES = ["cpu"] + (["cuda:0"] if wp.is_cuda_available() else [])
if os.environ.get("WARP_PD_TEST_DEVICES"):
    DEVICES = [d for d in os.environ["WARP_PD_TEST_DEVICES"].split(",") if d in DEVICES]


@pytest.fixture(params=DEVICES)
def device(request):
    return request.param


# A small elastic-plastic-brittle block: the base that tests modify.
BLOCK = {
    "scenario": {"name": "block"},
    "material": {"density_kg_m3": 920.0, "youngs_modulus_Pa": 0.89e9, "yield_strength_Pa": 2.12e6,
                 "compressive_strength_Pa": 3.07e6},
    "body": {"points": [6, 5, 4], "spacing_m": 0.1, "horizon_ratio": 3.0},
    "time": {"dt_s": 1e-5, "duration_s": 1e-3},
    "output": {"snapshot_interval_s": 0.0},
}


def make_scenario(**changes) -> Scenario:
    """BLOCK with sections updated (a value of None removes the key)."""
    table = copy.deepcopy(BLOCK)
    for section, values in changes.items():
        if values is None:
            table.pop(section, None)
            continue
        node = table.setdefault(section, {})
        for k, v in values.items():
            if v is None:
                node.pop(k, None)
            else:
                node[k] = v
    return parse(Scenario, table)


class Sim:
    """A scenario's model, its solver and a fresh state, stepped at the scenario's dt."""

    def __init__(self, cfg: Scenario, device: str, history_rows: int = 1, dt_s: float | None = None):
        from warp_pd.model import build_model
        from warp_pd.solver import Solver

        self.config = cfg
        self.model = build_model(cfg, device)
        self.solver = Solver(self.model, cfg.numerics, cfg.output.series_every_steps)
        self.state = self.solver.new_state(history_rows)
        self.dt_s = cfg.time.dt_s if dt_s is None else dt_s

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            self.solver.step(self.state, self.dt_s)

    def stepper(self, block: int):
        from warp_pd.solver import Stepper

        return Stepper(self.solver, self.state, self.dt_s, block)
