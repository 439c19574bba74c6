"""Scenario configuration: frozen, validated dataclasses parsed from a TOML file.

Units are SI throughout; each field's docstring (its `spec` doc) names the unit.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from .errors import ConfigError
from .overrides import apply_overrides, override_text
from .schema import (all_positive, in_range, non_negative, nonzero_vector, parse, positive,
                     spec)

Vec3 = tuple[float, float, float]
FACES = ("x-", "x+", "y-", "y+", "z-", "z+")
# G_0 = kappa K delta s_0^2: the work to break every bond across a unit crack face,
# G_0 = (pi s_0^2 / 2) int_0^delta c(xi) xi^4 dxi (Silling & Askari 2005), with c = 18 K/(pi delta^4)
# (constant, kappa = 9/5) or c = 54 K/(pi delta^4) (1 - xi^2/delta^2) (parabolic, kappa = 54/35).
# Checkpoints cost ~0.03 s for the paper's case (docs/performance.md): every 5 minutes is 0.01%.
DEFAULT_CHECKPOINT_EVERY_S = 300.0
FRACTURE_ENERGY_FACTOR = {"constant": 9.0 / 5.0, "parabolic": 54.0 / 35.0}


@dataclass(frozen=True, kw_only=True)
class ScenarioInfo:
    name: str = spec("short name of the scenario (it names run folders: 1-64 characters, no path separators)",
                     check=lambda v: None if re.fullmatch(r"[^/\\\x00-\x1f]{1,64}", v) and v not in (".", "..")
                     else f"must be 1-64 characters with no '/', '\\' or control characters, got {v!r}")
    description: str = spec("one line saying what the scenario models", "")
    reference: str | None = spec("published results to print beside ours", None,
                                 choices=(None, "jia_ju_wang_table2"))


@dataclass(frozen=True, kw_only=True)
class Material:
    density_kg_m3: float = spec("mass density rho [kg/m^3]", check=positive)
    youngs_modulus_Pa: float = spec("Young's modulus E [Pa]", check=positive)
    poisson_ratio: float = spec("Poisson ratio nu [-]; bond-based PD in 3D fixes it at 1/4", 0.25)
    yield_strength_Pa: float | None = spec(
        "yield strength sigma_s [Pa]; bonds yield in compression at s_Y = sigma_s/(3K) (Eq 11); "
        "omit for an elastic material", None, check=positive)
    compressive_strength_Pa: float | None = spec(
        "compressive strength sigma_c [Pa]: s_c = -sigma_c/E, s_0 = |s_c|/strength_ratio (Eq 10, sec 3.1)",
        None, check=positive)
    tensile_strength_Pa: float | None = spec(
        "tensile strength sigma_t [Pa]: s_0 = sigma_t/E, s_c = -strength_ratio*s_0 (Eq 10)",
        None, check=positive)
    flexural_strength_Pa: float | None = spec(
        "flexural strength sigma_f [Pa] of a beam of height h (the body's z size): the tensile strength "
        "follows from Jin et al.'s mean strength criterion, sigma_t = sigma_f (1 - D/h), "
        "D = h/2 (sigma_f - sigma_y)/sigma_f (Eq 21-22), with sigma_y = yield_strength_Pa",
        None, check=positive)
    failure_criterion: str = spec(
        "what sets the critical stretch s_0: 'strength', the tensile, flexural or compressive strength "
        "(Eq 10, 21-22; the paper); 'fracture_energy', fracture_energy_J_m2 and the horizon (the strengths "
        "then set only the yield)", "strength", choices=("strength", "fracture_energy"))
    fracture_energy_J_m2: float | None = spec(
        "critical energy release rate G_0 [J/m^2], used where failure_criterion = 'fracture_energy': s_0 from "
        "G_0 and the horizon, the same for every lattice spacing (Silling & Askari 2005): s_0 = sqrt(5 G_0 / (9 K delta)) for the constant micromodulus, "
        "sqrt(35 G_0 / (54 K delta)) for the parabolic one; s_c = -strength_ratio*s_0", None, check=positive)
    strength_ratio: float = spec("compressive over tensile critical stretch |s_c|/s_0 [-]", 4.0,
                                 check=positive)
    compressive_failure: str = spec(
        "compressive bond failure rule: 'total_stretch' breaks a bond when its total stretch "
        "reaches s_c (the paper's literal reading), 'never' keeps compressed bonds",
        "total_stretch", choices=("total_stretch", "never"))
    broken_bond_compression: str = spec(
        "what a broken bond still does: 'none', nothing; 'capped', it pushes when compressed (never pulls) "
        "with the force the intact bond would have, c s, capped at the intact bond's largest compressive "
        "force c min(s_Y, |s_c|), as a broken bond of bonded-particle DEM leaves a contact behind",
        "none", choices=("none", "capped"))

    def validate(self, path):
        if (self.broken_bond_compression == "capped" and self.damage and not self.plastic
                and self.compressive_failure == "never"):
            raise ConfigError(f"{path}.broken_bond_compression",
                              "'capped' needs a cap: give yield_strength_Pa, or let bonds break in compression")
        if abs(self.poisson_ratio - 0.25) > 1e-12:
            raise ConfigError(f"{path}.poisson_ratio",
                              f"bond-based peridynamics in 3D has nu = 1/4 only, got {self.poisson_ratio}")
        given = [k for k in ("compressive_strength_Pa", "tensile_strength_Pa", "flexural_strength_Pa")
                 if getattr(self, k) is not None]
        if len(given) > 1:
            raise ConfigError(f"{path}.{given[1]}", f"give only one of {', '.join(given)}")
        if self.failure_criterion == "fracture_energy" and self.fracture_energy_J_m2 is None:
            raise ConfigError(f"{path}.fracture_energy_J_m2", "is needed with failure_criterion = 'fracture_energy'")
        if self.flexural_strength_Pa is not None and self.yield_strength_Pa is None:
            raise ConfigError(f"{path}.yield_strength_Pa", "is needed with flexural_strength_Pa (Eq 22)")

    @property
    def bulk_modulus_Pa(self) -> float:
        """K = E / (3 (1 - 2 nu)) [Pa]; 2E/3 at nu = 1/4."""
        return self.youngs_modulus_Pa / (3.0 * (1.0 - 2.0 * self.poisson_ratio))

    @property
    def damage(self) -> bool:
        if self.failure_criterion == "fracture_energy":
            return True
        return any(x is not None for x in (self.compressive_strength_Pa, self.tensile_strength_Pa,
                                           self.flexural_strength_Pa))

    def tensile_strength_from_flexural(self, height_m: float) -> float:
        """sigma_t = sigma_f (1 - D/h), D = (h/2)(sigma_f - sigma_y)/sigma_f (Eq 21-22) [Pa]."""
        sf, sy = self.flexural_strength_Pa, self.yield_strength_Pa
        offset = 0.5 * height_m * (sf - sy) / sf
        return sf * (1.0 - offset / height_m)

    @property
    def plastic(self) -> bool:
        return self.yield_strength_Pa is not None

    def critical_stretch(self, height_m: float, horizon_m: float, micromodulus: str) -> tuple[float, float]:
        """(s_0 > 0, s_c = -strength_ratio s_0 < 0) [-] for a body of height h [m] and horizon delta
        [m] with the given micromodulus profile; (inf, -inf) for a material without strengths.
        Whether bonds break at s_c is `compressive_failure`."""
        if self.failure_criterion == "fracture_energy":
            s0 = math.sqrt(self.fracture_energy_J_m2 / (FRACTURE_ENERGY_FACTOR[micromodulus] * self.bulk_modulus_Pa
                                                        * horizon_m))
        elif self.flexural_strength_Pa is not None:
            s0 = self.tensile_strength_from_flexural(height_m) / self.youngs_modulus_Pa
        elif self.tensile_strength_Pa is not None:
            s0 = self.tensile_strength_Pa / self.youngs_modulus_Pa
        elif self.compressive_strength_Pa is not None:
            s0 = self.compressive_strength_Pa / self.youngs_modulus_Pa / self.strength_ratio
        else:
            return math.inf, -math.inf
        return s0, -self.strength_ratio * s0

    @property
    def yield_stretch(self) -> float:
        """s_Y = sigma_s / (3K) [-] (Eq 11); inf for an elastic material."""
        if self.yield_strength_Pa is None:
            return math.inf
        return self.yield_strength_Pa / (3.0 * self.bulk_modulus_Pa)


@dataclass(frozen=True, kw_only=True)
class Body:
    name: str = spec("name of the body; its output group in results.h5 (e.g. /ice/damage_mean)", "ice")
    size_m: Vec3 | None = spec("box edge lengths (x, y, z) [m]", None, check=all_positive)
    points: tuple[int, int, int] | None = spec("lattice points along x, y, z [-]", None,
                                               check=all_positive)
    spacing_m: float | None = spec("lattice spacing dx [m]", None, check=positive)
    origin_m: Vec3 = spec("corner of the box with the smallest coordinates [m]", (0.0, 0.0, 0.0))
    horizon_ratio: float = spec("horizon over spacing m = delta/dx [-]", 3.0, check=in_range(1.0, 20.0))
    micromodulus: str = spec("micromodulus profile: 'parabolic' (Eq 4) or 'constant' (Eq 3)",
                             "parabolic", choices=("parabolic", "constant"))
    surface_correction: str = spec(
        "stiffen the bonds near free surfaces, which have fewer bonds than a bulk point: 'none' (the "
        "paper), 'volume' (each bond by a bulk point's family volume over the mean of its ends'), "
        "'energy' (Le & Bobaru: per point and axis the bulk strain energy density over the point's, "
        "combined per bond direction)", "none", choices=("none", "volume", "energy"))

    def validate(self, path):
        given = [x is not None for x in (self.size_m, self.points, self.spacing_m)]
        if sum(given) != 2:
            raise ConfigError(f"{path}.size_m", "give exactly two of size_m, points and spacing_m")
        if self.size_m is not None and self.points is not None:
            dxs = [s / n for s, n in zip(self.size_m, self.points)]
            # dx is size_x / points_x; the other sizes may be rounded to 0.1% of a spacing.
            if max(dxs) - min(dxs) > 1e-3 * max(dxs):
                raise ConfigError(f"{path}.points",
                                  f"size_m / points must give one cubic spacing, got {dxs}")
        if self.spacing_m is not None and self.size_m is not None:
            n = [s / self.spacing_m for s in self.size_m]
            if any(abs(x - round(x)) > 1e-3 or round(x) < 1 for x in n):
                raise ConfigError(f"{path}.size_m", f"size_m / spacing_m must be whole numbers, got {n}")

    @property
    def dx(self) -> float:
        if self.spacing_m is not None:
            return self.spacing_m
        return self.size_m[0] / self.points[0]

    @property
    def shape(self) -> tuple[int, int, int]:
        if self.points is not None:
            return self.points
        return tuple(int(round(s / self.spacing_m)) for s in self.size_m)


@dataclass(frozen=True, kw_only=True)
class Region:
    box_min_m: Vec3 = spec("lower corner of the box holding the set's points [m]")
    box_max_m: Vec3 = spec("upper corner of the box holding the set's points [m]")
    velocity_m_s: Vec3 = spec("prescribed velocity of the set's points (zero: held in place) [m/s]",
                              (0.0, 0.0, 0.0))
    components: tuple[str, ...] = spec("which velocity components are prescribed, from x, y, z (the others "
                                       "stay free: a symmetry plane prescribes one)", ("x", "y", "z"))

    def validate(self, path):
        if not self.components or any(c not in ("x", "y", "z") for c in self.components):
            raise ConfigError(f"{path}.components", f"must list some of x, y, z, got {list(self.components)}")
        if any(lo > hi for lo, hi in zip(self.box_min_m, self.box_max_m)):
            raise ConfigError(f"{path}.box_max_m", "must not be below box_min_m")


@dataclass(frozen=True, kw_only=True)
class Boundary:
    fixed_faces: tuple[str, ...] = spec(
        f"faces of the box whose points are held fixed, from {', '.join(FACES)}", ())
    fixed_layers: int = spec("how many lattice layers at each fixed face are held [-]", 3,
                             check=positive)
    regions: dict[str, Region] = spec("further boundary sets, by name: points in a box with prescribed "
                                      "velocity components", {})

    def validate(self, path):
        for face in self.fixed_faces:
            if face not in FACES:
                raise ConfigError(f"{path}.fixed_faces", f"unknown face {face!r}; use {', '.join(FACES)}")


@dataclass(frozen=True, kw_only=True)
class Oscillator:
    mass_kg: float = spec("structure mass M [kg] (Eq 17)", check=positive)
    stiffness_N_m: float = spec("structural stiffness K [N/m] (Eq 17)", check=positive)
    damping_ratio: float = spec("damping ratio zeta [-], C = 2 zeta sqrt(K M)", 0.0,
                                check=in_range(0.0, 1.0))
    direction: Vec3 | None = spec(
        "direction of the oscillator's displacement u; default: the ice drift, opposite to the "
        "cylinder's motion", None, check=nonzero_vector)


@dataclass(frozen=True, kw_only=True)
class Cylinder:
    diameter_m: float = spec("cylinder diameter D [m]", check=positive)
    axis: Vec3 = spec("direction of the cylinder axis [-]", (0.0, 0.0, 1.0), check=nonzero_vector)
    center_m: Vec3 = spec("a point on the axis at t = 0 [m]")
    standoff_m: float | None = spec(
        "if given, slide the cylinder along its motion direction so that its surface starts "
        "this far from the nearest point [m]", None, check=non_negative)
    speed_m_s: float = spec("prescribed speed of the cylinder relative to the body, e.g. ice drift v0 [m/s]",
                            0.0, check=non_negative)
    direction: Vec3 | None = spec("direction of the prescribed motion [-]", None, check=nonzero_vector)
    sdof: Oscillator | None = spec("single-degree-of-freedom oscillator; omit for a rigidly driven cylinder",
                                   None)
    no_failure_depth_m: float = spec(
        "bonds of points within this distance of the cylinder's starting surface never break (a "
        "loading pin or support spreads its load over a contact width the lattice cannot resolve) [m]",
        0.0, check=non_negative)
    no_failure_zone: str = spec(
        "what the zone's bonds keep: 'unbroken' (they never break but may yield) or 'elastic' "
        "(they neither break nor yield, so no row of points under a line contact crushes)",
        "unbroken", choices=("unbroken", "elastic"))

    def validate(self, path):
        if self.direction is None and (self.speed_m_s > 0 or self.standoff_m is not None):
            raise ConfigError(f"{path}.direction", "is required when speed_m_s > 0 or standoff_m is set")
        if self.sdof is not None and self.sdof.direction is None and self.direction is None:
            raise ConfigError(f"{path}.sdof.direction", "is required when the cylinder has no motion direction")

    @property
    def radius_m(self) -> float:
        return 0.5 * self.diameter_m


@dataclass(frozen=True, kw_only=True)
class Probe:
    point_m: Vec3 = spec("the lattice point nearest this position is watched [m]")
    direction: Vec3 = spec("its displacement along this direction is recorded as /<body>/<probe> [m]",
                           (0.0, 0.0, 1.0), check=nonzero_vector)


@dataclass(frozen=True, kw_only=True)
class Failure:
    cylinder: str = spec("the cylinder whose load defines failure (e.g. the loading pin)")
    load_drop_fraction: float = spec("failure once the smoothed load falls below (1 - this) x its peak [-]",
                                     0.5, check=in_range(0.0, 1.0))
    smoothing_s: float = spec("moving-average window of the load for the failure test [s]", 1e-4,
                              check=positive)
    deflection_probe: str | None = spec("probe giving the deflection reported at failure", None)
    stop: bool = spec("end the run at failure (else run to time.duration_s)", True)
    run_on_s: float = spec("simulated time the run goes on after failure is detected, so the snapshots "
                           "show the crack running through [s]", 0.0, check=non_negative)


@dataclass(frozen=True, kw_only=True)
class Time:
    dt_s: float = spec("time step [s]", check=positive)
    duration_s: float = spec("simulated duration [s]", check=positive)
    allow_unstable_dt: bool = spec("run even if dt_s is above the sharp stability limit", False)


@dataclass(frozen=True, kw_only=True)
class Numerics:
    precision: str = spec("floating point precision of the particle arrays", "float32",
                          choices=("float32", "float64"))
    cpu_threads: int = spec("threads sharing the bond forces on the CPU; 0 for one per core", 0,
                            check=non_negative)
    deterministic: bool = spec(
        "CUDA: add the energy series' sums (output.energy_series) in Warp's deterministic mode; the step "
        "itself is bit-identical run to run on every device (fixed-point contact and damage sums)", False)
    bond_evaluation: str = spec(
        "'pairs': each bond evaluated once for both ends (CPU only, half the arithmetic); 'packets': as "
        "pairs, eight points at a time in SIMD registers (CPU only; bodies that fill a lattice box, the MP + "
        "damage law; forces equal to pairs' to round-off); 'directed': once from each end (any device); "
        "'auto': packets on the CPU where they apply, else pairs; directed on CUDA", "auto",
        choices=("auto", "pairs", "packets", "directed"))
    bond_layout: str = spec(
        "'stencil': a point's partners and their reference positions from the lattice index (no stored "
        "partner: 4 B less per bond); 'explicit': stored per bond; 'auto': on CUDA the stencil for bodies of "
        "2^18 points or more (one thread a point; faster there on the H100), else explicit where it fits the "
        "device, else stencil", "auto",
        choices=("auto", "stencil", "explicit"))
    bond_lanes: int = spec(
        "threads sharing each point's bonds (1, 2, 4, ... 32); 0 picks: one on the CPU, on CUDA enough "
        "that small bodies still fill the card", 0, choices=(0, 1, 2, 4, 8, 16, 32))
    fast_math: bool = spec(
        "CUDA: the bond forces with approximate square roots and divisions (nvcc --use_fast_math): "
        "1.2-1.3x faster on an H200 (the step is bound by the bond law's arithmetic), about 2 ulp per "
        "operation instead of 0.5 (docs/accuracy.md); no effect on the CPU", False)
    launch_overlap: bool = spec(
        "CUDA, compute capability 9.0+: in a block's graph, each of a step's kernels launches while the one "
        "before it finishes and waits in hardware for its results (programmatic dependent launch); the same "
        "bits either way", True)
    stiffness_iterations: int = spec(
        "most matrix-free Lanczos iterations for the sharp stable time step (stops when converged)", 80,
        check=positive)


@dataclass(frozen=True, kw_only=True)
class Contact:
    short_range: bool = spec(
        "repel pairs of points that have no intact bond between them (broken bonds, fragments meeting) "
        "once closer than d_ij = min(0.9 |x0_j - x0_i|, distance_ratio dx), as EMU and LAMMPS peri do", False)
    distance_ratio: float = spec("contact distance over the lattice spacing, d_max/dx [-] (EMU, LAMMPS: 1.35)",
                                 1.35, check=in_range(0.1, 3.0))
    stiffness_ratio: float = spec(
        "contact spring over the PMB micromodulus c = 18 K/(pi delta^4), whatever the profile: a pair pushes "
        "with stiffness_ratio c V_j (d_ij - r)/delta per unit volume [-] (EMU, LAMMPS: 15)", 15.0, check=positive)
    friction: float = spec(
        "Coulomb friction coefficient mu between points in contact [-]; 0 for frictionless", 0.0,
        check=in_range(0.0, 2.0, hi_open=False))
    skin_ratio: float = spec(
        "Verlet skin over the lattice spacing [-]: the contact pair list holds pairs within d_max + skin and is "
        "rebuilt once any point has moved half the skin since the last build", 0.3, check=in_range(0.01, 2.0))
    pair_capacity: int = spec("most contact candidates a point's list holds, and points a cell of the search "
                              "holds; a run that needs more stops with an error naming this field [-]", 64,
                              check=in_range(4, 1025))


@dataclass(frozen=True, kw_only=True)
class Iso19906:
    strength_coefficient_Pa: float | None = spec(
        "ice strength coefficient C_R [Pa] of ISO 19906's global crushing pressure "
        "p_G = C_R (h/1 m)^n (w/h)^-0.16; 2.8e6 for Arctic (Beaufort Sea) data, 2.4e6 sub-Arctic (Barents "
        "Sea), 1.8e6 temperate (Baltic Sea); omit to report 1.8 and 2.8 MPa side by side", None, check=positive)


@dataclass(frozen=True, kw_only=True)
class Output:
    series_every_steps: int = spec("record the time series every this many steps [-]", 1, check=positive)
    flush_interval_s: float = spec("simulated time between flushes of results.h5 [s]", 0.1, check=positive)
    snapshot_interval_s: float = spec("simulated time between VTK snapshots [s]; 0 for none", 0.5,
                                      check=non_negative)
    checkpoint_every_s: float = spec("wall-clock seconds between checkpoints (checkpoint.h5), so that a run "
                                     "killed by SIGKILL, the OOM killer or a lost machine can be resumed; "
                                     "0 for none (a stopped run still writes one)", DEFAULT_CHECKPOINT_EVERY_S,
                                     check=non_negative)
    energy_series: bool = spec("also record the body's strain and kinetic energy in every series row "
                               "(<body>/strain_energy, <body>/kinetic_energy [J]); one more bond pass per "
                               "recorded step", False)
    structure: str | None = spec("name of the cylinder whose load statistics the summary reports; "
                                 "default: the one with an oscillator, else the first", None)


@dataclass(frozen=True, kw_only=True)
class Scenario:
    scenario: ScenarioInfo = spec("what the scenario is")
    material: Material = spec("material law")
    body: Body = spec("the discretised body (a box of lattice points)")
    time: Time = spec("time stepping")
    boundary: Boundary = spec("boundary sets", Boundary())
    cylinders: dict[str, Cylinder] = spec("rigid cylinders in contact with the body, by name", {})
    probes: dict[str, Probe] = spec("points whose displacement is recorded every row, by name", {})
    failure: Failure | None = spec("detect structural failure from a cylinder's load (beam tests)", None)
    contact: Contact = spec("contact between points", Contact())
    iso19906: Iso19906 = spec("ISO 19906 global ice crushing load printed beside an ice run's", Iso19906())
    numerics: Numerics = spec("numerical options", Numerics())
    output: Output = spec("what is written and how often", Output())

    def validate(self, path):
        if self.output.structure is not None and self.output.structure not in self.cylinders:
            raise ConfigError("output.structure", f"no cylinder named {self.output.structure!r}")
        reserved = {self.body.name, "time", "cylinders"}
        for name in list(self.cylinders) + list(self.probes):
            if name in reserved:
                raise ConfigError(f"cylinders.{name}", f"the name {name!r} is taken by an output group")
        if self.failure is not None:
            if self.failure.cylinder not in self.cylinders:
                raise ConfigError("failure.cylinder", f"no cylinder named {self.failure.cylinder!r}")
            if self.failure.deflection_probe is not None and self.failure.deflection_probe not in self.probes:
                raise ConfigError("failure.deflection_probe", f"no probe named {self.failure.deflection_probe!r}")
        if sum(c.sdof is not None for c in self.cylinders.values()) > 1:
            raise ConfigError("cylinders", "at most one cylinder may carry an sdof oscillator")
        if self.time.dt_s > self.time.duration_s:
            raise ConfigError("time.dt_s", "is longer than time.duration_s")

    def critical_stretch(self) -> tuple[float, float]:
        """(s_0, s_c) [-] of the body's material at the body's height, horizon and micromodulus."""
        b = self.body
        return self.material.critical_stretch(b.shape[2] * b.dx, b.horizon_ratio * b.dx, b.micromodulus)

    @property
    def structure_name(self) -> str | None:
        if self.output.structure is not None:
            return self.output.structure
        for name, cyl in self.cylinders.items():
            if cyl.sdof is not None:
                return name
        return next(iter(self.cylinders), None)


@dataclass(frozen=True, kw_only=True)
class LoadedScenario:
    """A parsed scenario with TOML text that reproduces it (stored with every run): the file
    itself, or, after `--set` overrides, the overridden table written out again."""

    config: Scenario
    text: str
    source: str


def builtin_names() -> list[str]:
    files = resources.files("warp_pd.scenarios")
    return sorted(p.name[:-5] for p in files.iterdir() if p.name.endswith(".toml"))


def builtin_text(name: str) -> str:
    return resources.files("warp_pd.scenarios").joinpath(f"{name}.toml").read_text()


def load_scenario(name_or_path: str, overrides: list[str] | None = None) -> LoadedScenario:
    """Read a built-in scenario by name or a TOML file by path, apply `--set` overrides, validate."""
    overrides = overrides or []
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise ConfigError("scenario", f"file not found: {name_or_path}")
        try:
            text, source = path.read_text(encoding="utf-8"), str(path.resolve())
        except UnicodeDecodeError as err:
            raise ConfigError("scenario", f"{name_or_path} is not UTF-8 text ({err.reason} at byte {err.start})") from None
    elif name_or_path in builtin_names():
        text, source = builtin_text(name_or_path), f"builtin:{name_or_path}"
    else:
        raise ConfigError("scenario", f"no built-in scenario or file named {name_or_path!r} "
                          f"(built-ins: {', '.join(builtin_names())})")
    return load_scenario_text(text, source, overrides)


def load_scenario_text(text: str, source: str, overrides: list[str] | None = None) -> LoadedScenario:
    """Parse scenario TOML text, apply `--set` overrides and validate."""
    overrides = overrides or []
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError("scenario", f"{source} is not valid TOML: {e}") from None
    if overrides:
        table = apply_overrides(table, overrides)
        text = override_text(text, source, overrides)
    config = parse(Scenario, table)
    return LoadedScenario(config=config, text=text, source=source)
