"""The State: everything that changes during a run, on the device.

A checkpoint is a dump of `State.saved_arrays()`; nothing time-varying lives anywhere else.
Arrays a scene does not need (plastic stretch without plasticity, bond flags without damage)
are not allocated.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np
import warp as wp

from .kernels.launch import LaunchPlan, RecordedLaunches
from .kernels.short_range import PairList, new_pair_list
from .kernels.fixed_point import DAMAGE_ONE
from .kernels.slots import clone_slots, from_storage, storage_order
from .kernels.types import BROKEN_BELOW
from .errors import WarpPdError
from .model import Model


SLOT_ARRAYS = ("bond_alive", "plastic_stretch")  # per bond slot, (max_bonds, n) (kernels/slots.py)


def host_shape(a: wp.array) -> tuple:
    """The shape of `a.numpy()` without the copy: a vec3 array of n is (n, 3)."""
    return tuple(a.shape) + tuple(getattr(a.dtype, "_shape_", ()))


@dataclass
class State:
    u: wp.array  # displacement at the current time level [m]
    v: wp.array  # velocity at the previous half step [m/s]
    acc: wp.array  # acceleration of the last force evaluation, in the plan's lanes of partial sums [m/s^2]
    bond_alive: wp.array | None  # uint8 per bond slot (max_bonds, n), 1 while intact (damage without plasticity)
    plastic_stretch: wp.array | None  # s_p per bond slot (max_bonds, n) [-]; BROKEN_STRETCH marks a broken bond
    broken_count: wp.array | None  # broken bonds per point [-]
    broken_total: wp.array  # int64 per bond-force partition, directed bonds broken so far
    damage_sum: wp.array  # int64 per partition, sum over points of the damage index (Eq 9) in 2^-32
    # (fixed point: kernels/fixed_point.py)
    step: wp.array  # int32[1], steps taken
    nonfinite: wp.array  # int32[1], set when a displacement became NaN or inf
    sdof_state: wp.array  # float64[2], oscillator u(n-1), u(n) [m]
    cylinder_center: wp.array  # vec3d per cylinder, axis point at the current time level [m]
    cylinder_push: wp.array  # int64, 3 per cylinder: F dt^2 of the last relocation in the model's
    # push quanta (fixed point, kernels/fixed_point.py); cylinder_forces_N() decodes it
    contacts: wp.array  # int32 per cylinder, points relocated in the last step
    history: wp.array  # float64 ring of time-series rows (kernels/structure.py: RowLayout)
    # Contact candidates of the short-range contact (None when off): derived from u, so neither
    # checkpointed nor cloned; any step after `assign` rebuilds it.
    pairs: PairList | None = None
    # The CPU launches of this state's steps, recorded once and replayed (kernels/launch.py):
    # each state, a clone included, records its own, since they point at its arrays.
    recorded_launches: RecordedLaunches = field(default_factory=RecordedLaunches, repr=False, compare=False)
    # The structures' update's kernel argument, which points at this state's arrays
    # (kernels/structure.py: structures_of); made at the first step.
    structures: object = field(default=None, repr=False, compare=False)
    # The plastic stretch in the CPU packet kernel's layout (kernels/packets.py: PacketStretch),
    # made at the first step; anything that writes the per-slot arrays other than a step must
    # call bond_state_changed.
    packet_stretch: object = field(default=None, repr=False, compare=False)

    def arrays(self) -> dict[str, wp.array]:
        return {f.name: getattr(self, f.name) for f in fields(self)
                if isinstance(getattr(self, f.name), wp.array)}

    def saved_arrays(self) -> dict[str, wp.array]:
        """What a checkpoint keeps: all but the acceleration, which each step recomputes first
        (and whose lane count depends on the device)."""
        return {k: a for k, a in self.arrays().items() if k != "acc"}

    def checkpoint_arrays(self) -> dict[str, np.ndarray]:
        """Host copies of `saved_arrays`, the per-slot ones flat in their memory order
        (kernels/slots.py: point-major where the array is a transposed view), as a checkpoint
        stores them."""
        return {k: storage_order(a.numpy(), not a.is_transposed) if k in SLOT_ARRAYS else a.numpy()
                for k, a in self.saved_arrays().items()}

    def load_checkpoint_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        """The inverse of checkpoint_arrays (per-slot arrays flat in this state's memory order);
        ValueError naming the first array that does not fit."""
        for name, arr in self.saved_arrays().items():
            host = arrays.get(name)
            if name in SLOT_ARRAYS and host is not None and host.size == arr.size:
                host = from_storage(host, *arr.shape, bond_major=not arr.is_transposed)
            if host is None or host.shape != host_shape(arr):
                raise ValueError(name)
            arr.assign(np.ascontiguousarray(host))
        self.bond_state_changed()

    def acceleration(self) -> np.ndarray:
        """The last force evaluation's acceleration per point, (n, 3) [m/s^2]: the lanes added."""
        lanes = self.acc.numpy().reshape(-1, self.u.shape[0], 3)
        total = lanes[0].copy()
        for part in lanes[1:]:  # in the integrator's order, so the sum is the same to the last bit
            total += part
        return total

    def cylinder_forces_N(self, model: Model, dt_s: float) -> np.ndarray:
        """Each cylinder's contact force of the last relocation, (count, 3) [N] (host copy)."""
        push = self.cylinder_push.numpy().reshape(-1, 3).astype(np.float64)
        return push * (model.push_quantum_kg_m / (dt_s * dt_s))

    def damage_total(self) -> float:
        """Sum over the points of the damage index (Eq 9) [-] (host copy)."""
        return float(self.damage_sum.numpy().sum()) / DAMAGE_ONE

    def intact(self) -> np.ndarray | None:
        """Per bond slot, (max_bonds, n), True while the bond holds (host copy); None for an
        elastic material that cannot break."""
        if self.bond_alive is not None:
            return self.bond_alive.numpy() != 0
        if self.plastic_stretch is not None:
            return self.plastic_stretch.numpy() < BROKEN_BELOW
        return None

    def clone(self) -> "State":
        copies = {name: clone_slots(a) for name, a in self.arrays().items()}  # per-slot arrays keep their order
        own = [f.name for f in fields(self)
               if f.name not in ("pairs", "recorded_launches", "structures", "packet_stretch")]  # a clone makes its own
        return State(**{name: copies.get(name) for name in own}, pairs=self.pairs)

    def assign(self, other: "State") -> None:
        """Copy `other`'s values into this state's arrays (keeps the arrays, so graphs stay valid)."""
        for name, arr in self.arrays().items():
            wp.copy(arr, getattr(other, name))
        if self.pairs is not None:  # as if never built
            self.pairs.rebuild.fill_(1)
            self.pairs.builds.zero_()
        self.bond_state_changed()

    def bond_state_changed(self) -> None:
        """Say that the per-slot bond state (plastic_stretch) was written other than by a step:
        the packet kernel's copy of it is gathered again before the next step."""
        if self.packet_stretch is not None:
            self.packet_stretch.synced = False


def new_state(model: Model, plan: LaunchPlan, history_rows: int, history_columns: int) -> State:
    """The initial state: at rest, undeformed, every bond intact; sized for `plan`'s lanes and
    counter slots (warp_pd/solver.py: Solver.new_state)."""
    d = model.device
    vec3 = model.vec3
    n = model.n_points
    nb = max(model.cylinders.count, 1)
    center = model.cylinders.center0.numpy() if model.cylinders.count else np.zeros((1, 3))
    return State(
        u=wp.zeros(n, dtype=vec3, device=d),
        v=wp.zeros(n, dtype=vec3, device=d),
        acc=wp.zeros(n * plan.lanes, dtype=vec3, device=d),
        bond_alive=model.slot_array(wp.uint8, 1) if model.damage and not model.broken_in_stretch else None,
        plastic_stretch=model.slot_array(model.scalar, 0) if model.plastic else None,
        broken_count=wp.zeros(n, dtype=wp.int32, device=d) if model.damage else None,
        broken_total=wp.zeros(plan.partitions, dtype=wp.int64, device=d),
        damage_sum=wp.zeros(plan.partitions, dtype=wp.int64, device=d),
        step=wp.zeros(1, dtype=wp.int32, device=d),
        nonfinite=wp.zeros(1, dtype=wp.int32, device=d),
        sdof_state=wp.zeros(2, dtype=wp.float64, device=d),
        cylinder_center=wp.array(center, dtype=wp.vec3d, device=d),
        cylinder_push=wp.zeros(3 * nb, dtype=wp.int64, device=d),
        contacts=wp.zeros(nb, dtype=wp.int32, device=d),
        history=wp.zeros((max(history_rows, 1), history_columns), dtype=wp.float64, device=d),
        pairs=_pair_list(model),
    )


def _pair_list(model: Model) -> PairList | None:
    """The short-range contact's candidate list; None when the contact is off."""
    if model.short_range is None:
        return None
    try:
        return new_pair_list(model.n_points, model.scalar, model.short_range.list_radius_m,
                             model.short_range.capacity, model.device)
    except OverflowError as err:
        raise WarpPdError(str(err)) from None
