"""What a particle run has cost so far: force evaluations, iterations, wall time.

A resumed run starts from the tally its checkpoint saved, and every relaxation of the
run adds its own, so the result files count the whole run, not one call.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["RunTally"]


@dataclass
class RunTally:
    """Running totals of one packing or inflation (mutable: it accumulates).

    Attributes
    ----------
    evaluations : int
        Force evaluations of LAMMPS (setup calls included).
    iterations : int
        FIRE iterations or MD steps.
    wall_s : float
        Wall time of the earlier calls of a resumed run (s); the current call's is
        added by whoever saves the tally.
    """

    evaluations: int = 0
    iterations: int = 0
    wall_s: float = 0.0

    def add(self, evaluations: int, iterations: int) -> None:
        """Add the work of one finished relaxation."""
        self.evaluations += evaluations
        self.iterations += iterations

    def set_since(self, base: "RunTally", evaluations: int, iterations: int) -> None:
        """Set the totals to ``base`` plus the work of a relaxation still in progress."""
        self.evaluations = base.evaluations + evaluations
        self.iterations = base.iterations + iterations
