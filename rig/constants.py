"""The drum's speed constants (thesis §3.5 and eq. 1.27)."""
from __future__ import annotations

SUPPLY_HZ_PER_DRUM_HZ = 16.1
"""Drive (supply) frequency per drum revolution per second; gear stage and motor poles folded in (thesis §3.5)."""

KMH_PER_DRUM_HZ = 12.0
"""Tangential drum speed at 1 Hz drum rotation (thesis eq. 1.27)."""
