"""The container of a particle run: wall, central disk and the Hertz stiffnesses.

The four numbers travel together from the packing parameters to LAMMPS's input, the
boundary callback and the numpy contact calculator; :class:`Container` carries them
as one record instead of a positional group.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

__all__ = ["Container", "container_area"]


def container_area(r_out: float, r_c: float) -> float:
    """Area between the wall and the central disk, ``π (r_out² − r_c²)`` (length²)."""
    return float(math.pi * (r_out ** 2 - r_c ** 2))


@dataclass(frozen=True)
class Container:
    """A circular wall around a fixed central disk, and the contact law.

    Attributes
    ----------
    r_out : float
        Wall radius (length units).
    r_c : float
        Central-disk radius (length units); 0 for none.
    kn : float
        Hertz stiffness of disk–disk and disk–central-disk contacts (force/length^1.5).
    kn_wall : float
        Hertz stiffness of disk–wall contacts (force/length^1.5).
    """

    r_out: float
    r_c: float
    kn: float
    kn_wall: float

    @property
    def area(self) -> float:
        """:func:`container_area` of this container (length²)."""
        return container_area(self.r_out, self.r_c)

    def with_r_c(self, r_c: float) -> "Container":
        """The same container with central-disk radius ``r_c`` (an inflation)."""
        return dataclasses.replace(self, r_c=r_c)

    def with_kn_wall(self, kn_wall: float) -> "Container":
        """The same container with wall stiffness ``kn_wall``."""
        return dataclasses.replace(self, kn_wall=kn_wall)
