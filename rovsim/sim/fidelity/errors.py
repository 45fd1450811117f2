"""The error of the map-fidelity model."""

from __future__ import annotations

from rovsim.errors import RovsimError

__all__ = ["MapFidelityError"]


class MapFidelityError(RovsimError):
    """Bad input to the map-fidelity model (the message says what is allowed)."""
