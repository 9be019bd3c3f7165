"""Names of the places of a floor plan, in the paper's notation where it fits.

* ``O3``            office 3 (kind ``office``)
* ``C1r`` / ``C1l`` the start of corridor C1 traversed in direction r / l (kind ``point``)
* ``EO3r``          the entrance of office 3 passed in direction r (kind ``point``); facing doors share
                    one entrance, named after the lower-numbered office
* ``J2s``           junction J2 reached by its south arm, heading north (kind ``junction``)
* ``H1s``           hall H1 entered by its south exit, heading north (kind ``hall``)
"""
from __future__ import annotations


def corridor_start_id(corridor: str, direction: str) -> str:
    return f"{corridor}{direction}"


def entrance_id(office_number: int, direction: str) -> str:
    return f"EO{office_number}{direction}"


def junction_arrival_id(junction: str, side: str) -> str:
    return f"{junction}{side}"


def hall_mouth_id(hall: str, side: str) -> str:
    return f"{hall}{side}"
