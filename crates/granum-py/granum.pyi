"""Granular micromechanics from Python.

Exact coarse graining of DEM frames (NumPy arrays in, fields out), granum's
split-bottom shear cell and its parameter study, and the products of
finished runs. All the work is done by granum's Rust crates.

Units are the simulation's: length d (mean-volume diameter), mass m (mean
particle mass), time sqrt(d/g).
"""

import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any, Literal, TypedDict

import numpy as np
import numpy.typing as npt

__version__: str

I_TO_P: int
"""Contact kind 0: two free particles; the stress-carrying segment runs x_I -> x_P."""

CONTACT_TO_P: int
"""Contact kind 1: a free particle P against a fixed particle or a wall; the
segment runs from the contact point c to x_P, and the contact also feeds the
boundary force and couple densities."""

FIELD_NAMES: list[str]
"""Names of every coarse-grained field, in output order."""

# aliases for the annotations below (not in the module at run time)
_ArrayLike = npt.ArrayLike
_FloatArray = npt.NDArray[np.float64]
_Coordinates = Literal["XZ", "X", "Z", "XYZ", "O"]
_Kernel = Literal["gaussian", "lucy"]

class Progress(TypedDict):
    """What a progress callback of :func:`run` and :func:`study` receives
    (a plain dict at run time; this class exists for type checkers only)."""

    label: str
    """The run's name (a study: the point's directory name)."""
    stage: Literal["walls", "fill", "shear", "done"]
    time: float
    """Simulated time within the run."""
    target: float
    """Shear: the end of the shear stage; settling stages: their time limit."""
    particles: int
    particle_steps_per_s: float
    eta_s: float | None
    """Estimated seconds to the end of the shear stage (None before it)."""

class Fields(Mapping[str, _FloatArray]):
    """Coarse-grained fields on a grid, as read-only NumPy arrays.

    A mapping from names to arrays: every field ("density", "velocity",
    "stress", ...) and its block standard error ("density_se", ...). A
    field's array has the grid's shape followed by its components: (nx, nz)
    for a scalar on an x-z grid, (nx, nz, 3) for a vector, (nx, nz, 3, 3) for
    a tensor (row-major; for the contact stress the first index is the force
    component, the second the branch component). Index [ix, iz] is the grid
    point (x[ix], z[iz]).

    Fields of one frame have no standard error: their _se arrays are NaN.
    Fields read with :func:`load` also carry the run's scenario, metrics and
    summary; for fields computed in memory those are None.
    """

    def __getitem__(self, name: str) -> _FloatArray:
        """The array called name (a field or a <field>_se standard error)."""
    def get(self, name: str, default: Any = None) -> _FloatArray | Any:
        """The array called name, or default when there is none."""
    def __contains__(self, name: object) -> bool: ...
    def __len__(self) -> int: ...
    def __iter__(self) -> Iterator[str]: ...
    def keys(self) -> list[str]:  # type: ignore[override]
        """Every array name: each field followed by its _se companion."""
    def items(self) -> list[tuple[str, _FloatArray]]:  # type: ignore[override]
        """(name, array) pairs in the order of keys()."""
    def to_dict(self) -> dict[str, _FloatArray]:
        """Every array and axis in a plain dict (as numpy.savez takes it)."""
    @property
    def names(self) -> list[str]:
        """Field names (without the _se companions), in output order."""
    @property
    def units(self) -> dict[str, str]:
        """Unit of each field in the simulation's units, by name."""
    @property
    def axes(self) -> dict[str, _FloatArray]:
        """Grid axes (cell midpoints) by name, resolved axes only."""
    @property
    def x(self) -> _FloatArray | None:
        """Grid midpoints along x (None when x is averaged over)."""
    @property
    def y(self) -> _FloatArray | None:
        """Grid midpoints along y (None when y is averaged over)."""
    @property
    def z(self) -> _FloatArray | None:
        """Grid midpoints along z (None when z is averaged over)."""
    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of a scalar field: the point counts of the resolved axes."""
    @property
    def meta(self) -> dict[str, Any]:
        """Coarse-graining metadata: kernel, width, cutoff, coordinates,
        window, samples per block, divisor of the averaged directions, domain."""
    @property
    def scenario(self) -> dict[str, Any] | None:
        """The run's resolved scenario (scenario.toml) as a dict (load only)."""
    @property
    def metrics(self) -> dict[str, Any] | None:
        """The run's metrics.json as a dict (load only)."""
    @property
    def summary(self) -> dict[str, Any] | None:
        """The run's run.json as a dict (load only)."""
    @property
    def path(self) -> str | None:
        """The run directory (load only)."""

def load(run_dir: str | os.PathLike[str]) -> Fields:
    """Loads the coarse-grained fields of a finished run directory
    (fields.npz: every field with its _se companion and the x, z axes) with
    its scenario (scenario.toml), metrics (metrics.json) and summary
    (run.json).

    Raises FileNotFoundError when the directory holds no finished run.
    """

def coarse_grain(
    positions: _ArrayLike,
    velocities: _ArrayLike,
    masses: _ArrayLike,
    *,
    box: _ArrayLike,
    grid: Sequence[int] | None = None,
    coordinates: _Coordinates = "XZ",
    kernel: _Kernel = "gaussian",
    width: float = 1.0,
    cutoff: float = 3.0,
    torques: _ArrayLike | None = None,
    contact_p: _ArrayLike | None = None,
    contact_force: _ArrayLike | None = None,
    contact_branch: _ArrayLike | None = None,
    contact_point: _ArrayLike | None = None,
    contact_kind: _ArrayLike | None = None,
    contact_normal: _ArrayLike | None = None,
    contact_couple: _ArrayLike | None = None,
    time: float = 0.0,
) -> Fields:
    """Coarse-grains one frame: N free particles and M contacts.

    Particles (free ones only; fixed wall particles enter as contact
    partners): positions, velocities (N, 3), masses (N,), optional torques
    (N, 3), the total contact torque on each particle (used only by the
    angular-momentum residual).

    Contacts, each physical contact once, oriented with P the free particle
    the force acts on:

    - contact_p (M,) int: index of P among the particles;
    - contact_force (M, 3): force on P (normal + tangential);
    - contact_branch (M, 3): x_P - x_I (minimum image) for contact_kind
      I_TO_P, x_P - c for CONTACT_TO_P;
    - contact_point (M, 3): the contact point c;
    - contact_kind (M,) int: I_TO_P (0) or CONTACT_TO_P (1);
    - contact_normal (M, 3), optional: unit normal from I to P (default:
      the branch direction, exact for spheres);
    - contact_couple (M, 3), optional: rolling + torsion couple on P.

    The grid: box = ((xlo, ylo, zlo), (xhi, yhi, zhi)); coordinates picks
    the resolved directions (XZ: x and z, averaged over y; O: one value for
    the whole box); grid gives the point counts of the resolved directions
    (or all three). Every field is per unit volume: sums are divided by the
    extent of the averaged directions.

    Kernel: "gaussian" of standard deviation width, cut off at cutoff *
    width and renormalised; "lucy" of radius width (cutoff unused).

    Shapes and values are checked (ValueError naming the argument).
    """

class TimeAverage:
    """Accumulates frames over a time window and gives the time-averaged
    fields with block standard errors.

    The window [t0, t1] is cut into n_blocks blocks of equal length; a frame
    belongs to the block its time falls in; frames outside the window are
    ignored. The mean is over all frames; the standard error is the spread
    of the block means (NaN with fewer than two non-empty blocks).
    """

    def __init__(
        self,
        *,
        box: _ArrayLike,
        t0: float,
        t1: float,
        grid: Sequence[int] | None = None,
        n_blocks: int = 8,
        coordinates: _Coordinates = "XZ",
        kernel: _Kernel = "gaussian",
        width: float = 1.0,
        cutoff: float = 3.0,
    ) -> None:
        """A new, empty accumulator (grid and kernel as for coarse_grain)."""
    def add(
        self,
        time: float,
        positions: _ArrayLike,
        velocities: _ArrayLike,
        masses: _ArrayLike,
        *,
        torques: _ArrayLike | None = None,
        contact_p: _ArrayLike | None = None,
        contact_force: _ArrayLike | None = None,
        contact_branch: _ArrayLike | None = None,
        contact_point: _ArrayLike | None = None,
        contact_kind: _ArrayLike | None = None,
        contact_normal: _ArrayLike | None = None,
        contact_couple: _ArrayLike | None = None,
    ) -> bool:
        """Adds one frame taken at time (arrays as for coarse_grain); returns
        False, adding nothing, when time is outside the window."""
    def fields(self) -> Fields:
        """The time-averaged fields of the frames added so far
        (RuntimeError when there are none)."""
    def wants(self, time: float) -> bool:
        """True when a frame at time would be added."""
    def merge(self, other: TimeAverage) -> None:
        """Adds the frames of another accumulator with the same grid, kernel,
        window and blocks."""
    @property
    def n_samples(self) -> int:
        """Number of frames added."""
    @property
    def block_counts(self) -> list[int]:
        """Frames added per block."""
    @property
    def window(self) -> tuple[float, float]:
        """The window (t0, t1)."""
    @property
    def n_blocks(self) -> int:
        """Number of blocks."""

def run(
    scenario: str | os.PathLike[str] | Mapping[str, Any] | None = None,
    *,
    out: str | os.PathLike[str] | None = None,
    threads: int = 1,
    mu: Sequence[float] | None = None,
    until: Literal["walls", "fill"] | None = None,
    start_from: str | os.PathLike[str] | None = None,
    progress: Callable[[Progress], None] | None = None,
    quiet: bool = False,
) -> Fields | None:
    """Runs (or continues) a split-bottom shear cell: walls, fill, shear,
    then the coarse-grained fields and metrics; returns load(out).

    scenario: a preset name ("smoke", "quick", "paper"), a path to a
    scenario TOML file, or a dict with the TOML's tables; a dict with the key
    "preset" starts from that preset and overrides its values, e.g.
    {"preset": "smoke", "stages": {"shear_time": 50.0}}. out: the run
    directory (default run-<name>); an unfinished run there is continued
    with its own scenario (scenario may then be omitted). mu: (mu_s, mu_r,
    mu_t) overriding the scenario's. until: stop after that stage (returns
    None). start_from: another run's stage file (stage_walls.bin,
    stage_fill.bin) to start from.

    The run goes on without the GIL. progress(dict) is called about twice a
    second (else a line goes to sys.stderr every few seconds unless quiet).
    Ctrl-C, or an exception raised by progress, stops the run between two
    chunks of steps and is raised here; the directory then continues from its
    last checkpoint when run again.
    """

class StudyResult(TypedDict, total=False):
    """What :func:`study` returns (a plain dict at run time; this class
    exists for type checkers only)."""

    selected: list[str]
    """Directory names of the distinct points selected."""
    plan: str
    """dry_run only: the plan as text."""
    out: str
    csv: str
    """Path of study.csv."""
    report: str
    """Path of report.html (findings, figures, table), as --collect draws it."""
    figures: list[str]
    """Paths of the figures drawn (fig*.png; an .svg beside each)."""
    rows: list[dict[str, Any]]
    """The study table, one dict per named point (None where no result)."""
    ran: list[str]
    """Point directories run to completion by this call."""
    failed: dict[str, str]
    """Point directories that failed, with the error."""

def study(
    preset: Literal["smoke", "quick", "paper"] = "smoke",
    *,
    out: str | os.PathLike[str] | None = None,
    points: Sequence[str] | None = None,
    campaigns: Sequence[str] | None = None,
    replicas: int = 1,
    shared_bed: bool = False,
    jobs: int | None = None,
    threads: int | None = None,
    dry_run: bool = False,
    collect: bool = False,
    progress: Callable[[Progress], None] | None = None,
    quiet: bool = False,
) -> StudyResult:
    """Runs the parameter study (campaigns A-F) of a preset in out (default
    study-<preset>), in this process, and writes study.csv, the figures and
    report.html.

    points ("A_0", "B_1", ...) or campaigns ("B", "C") select what to run
    (neither: everything); replicas runs every point with independent seeds;
    shared_bed starts every point's shear from one bed per replica. jobs
    points run side by side on threads threads each (default: chosen from
    the cell size and the cores). dry_run returns the plan without running;
    collect only builds the table, figures and report from finished points.

    The directory is the command line's (granum study --status / --collect
    work on it). Progress, Ctrl-C and a raising progress callback behave as
    in run(); finished points are kept and unfinished ones continue from
    their checkpoints when the study is run again.
    """

def preset(name: Literal["smoke", "quick", "paper"]) -> dict[str, Any]:
    """The scenario of a built-in preset as a dict with every value written
    out; change it and pass it to run()."""

def scenario(scenario: str | os.PathLike[str] | Mapping[str, Any]) -> dict[str, Any]:
    """A scenario as run() takes it, parsed, validated and resolved into a
    dict with every value (ValueError with the parser's diagnostics)."""
