"""Type stubs of coopnav (docs/python.md)."""

import os
from typing import Any, Literal, Sequence

import numpy as np
import numpy.typing as npt

__all__ = ["Archive", "CoopnavError", "Design", "Scenario", "run", "simulate"]

class CoopnavError(ValueError):
    """Bad input: the message is the CLI's, naming the file, the key and the line and
    column (``scenario.toml:12:5: key `baseline[1].weight`: ...``)."""

    path: str
    """The file (or the ``path`` label of TOML text)."""
    key: str
    """The key at fault, dotted; empty when the whole file is."""
    line: int | None
    """1-based line, where the file gives it."""
    column: int | None
    """1-based column, where the file gives it."""

DesignLike = Design | str | os.PathLike[str]
"""A ``Design``, or the path of a design file (or of an archive of one solution)."""

class Scenario:
    """A validated scenario (docs/spec.md §1)."""

    @staticmethod
    def load(path: str | os.PathLike[str]) -> Scenario:
        """Reads and validates a scenario file; raises CoopnavError."""
    @staticmethod
    def from_toml(text: str, path: str = "<string>") -> Scenario:
        """Reads a scenario from TOML text; ``path`` names it in messages and is where the
        files it names are read from."""
    @property
    def name(self) -> str: ...
    @property
    def uavs(self) -> int:
        """The number of UAVs."""
    @property
    def baselines(self) -> list[str]:
        """The baselines' (flight phases') names."""
    @property
    def fingerprint(self) -> str:
        """The fingerprint archives record."""
    def richest(self) -> Design:
        """The richest design."""
    def evaluate(self, design: DesignLike) -> dict[str, Any]:
        """The dict ``coopnav evaluate --json`` prints for ``design``, float for float."""
    def genome_bounds(self) -> list[int]:
        """Gene g takes the integers 0 to bounds[g] - 1 (docs/spec.md §6)."""
    def decode(self, genome: Sequence[int]) -> Design:
        """The design of a genome (the hardware mask applied)."""
    def encode(self, design: DesignLike) -> list[int]:
        """The genome of a design."""
    def evaluate_genomes(
        self, genomes: Sequence[Sequence[int]]
    ) -> tuple[list[list[float]], list[list[float]]]:
        """Per genome, its objectives (sensor cost, communication, computation) and each
        baseline's worst ratio (<= 1 meets the requirement); the caches are kept."""
    def _rust_evaluate_rate(self, designs: Sequence[DesignLike], seconds: float) -> float:
        """Measurement aid: ``evaluate``'s work in Rust alone, evaluations per second."""

class Design:
    """One design of a scenario."""

    @staticmethod
    def load(
        scenario: Scenario, path: str | os.PathLike[str], index: int | None = None
    ) -> Design:
        """A design file, or solution ``index`` (1-based) of an archive file."""
    @staticmethod
    def from_toml(scenario: Scenario, text: str, path: str = "<string>") -> Design:
        """A design from the TOML text of a design file."""
    def to_toml(
        self, path: str | os.PathLike[str] | None = None, force: bool = False
    ) -> str | None:
        """The design file's text, or written to ``path`` (atomically; an existing file is
        replaced only with ``force``)."""
    @property
    def uavs(self) -> int: ...
    @property
    def sensor_cost(self) -> float: ...

class Archive:
    """A Pareto front: designs with their objectives, in the archive file's order."""

    @staticmethod
    def load(scenario: Scenario, path: str | os.PathLike[str]) -> Archive:
        """Reads an archive file of ``scenario``."""
    @property
    def objectives(self) -> npt.NDArray[np.float64]:
        """Shape (len, 3): sensor cost, communication, computation."""
    @property
    def designs(self) -> list[Design]: ...
    @property
    def run_info(self) -> dict[str, Any] | None:
        """The ``[run]`` table's facts (seed, evaluations, hypervolume, ...)."""
    def hypervolume(self, reference_point: Sequence[float] | None = None) -> float:
        """Against ``reference_point`` (default: the run's, else coopnav's own)."""
    def to_toml(
        self, path: str | os.PathLike[str] | None = None, force: bool = False
    ) -> str | None:
        """The archive file's text, or written to ``path``."""
    def merge(self, other: Archive) -> Archive:
        """The non-dominated union, every solution re-evaluated (as ``coopnav merge``)."""
    def __len__(self) -> int: ...
    def __getitem__(self, index: int) -> Design: ...

def run(
    scenario: Scenario,
    seed: int | None = None,
    effort: str | float | None = None,
    threads: int | None = None,
) -> Archive:
    """``coopnav run --seed SEED --effort EFFORT --threads THREADS``: the same archive.
    Ctrl+C raises KeyboardInterrupt within about one epoch of the analysis."""

def simulate(
    scenario: Scenario,
    design: DesignLike,
    runs: int | Literal["auto"] | None = None,
    seed: int = 1,
    max_runs: int | None = None,
) -> dict[str, Any]:
    """``coopnav simulate --json``: the Monte Carlo validation of ``design`` (runs default
    ``"auto"``)."""
