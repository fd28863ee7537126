"""coopnav from Python: scenarios, designs, evaluation, runs, archives and the Monte Carlo
validation of multi-UAV cooperative navigation designs (docs/python.md).

The numbers are coopnav's own: ``Scenario.evaluate`` returns what ``coopnav evaluate --json``
prints, and ``run`` the archive ``coopnav run`` writes for the same seed and effort.
"""

from ._core import Archive, CoopnavError, Design, Scenario, run, simulate

__all__ = ["Archive", "CoopnavError", "Design", "Scenario", "run", "simulate"]
