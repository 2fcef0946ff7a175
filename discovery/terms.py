"""What each data-driven term means physically, for the reports (runs and dyno alike).

The run kernel's force terms are functions of the travel x [m] and its rate v [m/s]
(`drive_sim.plant.config.DATA_TERM_NAMES`); the dyno's use the stroke x and velocity v.
"""
from __future__ import annotations

MEANING = {
    "x": "a stiffness the model lacks (spring rate off, or a gas/air spring's linear part)",
    "v": "a viscous damping the model lacks (damping coefficient off)",
    "sign(v)": "a constant force against the motion: Coulomb friction of seals or bushings",
    "x*sign(v)": "friction that grows with the stroke: a position-dependent clamp or a friction "
                 "damper whose normal force rises with travel (hysteresis loop widening with x)",
    "x*v": "damping that changes along the stroke (position-sensitive valving, a bypass groove)",
    "x^2": "an asymmetric progression: the force grows faster in compression than in rebound",
    "x^3": "a symmetric hardening spring (progressive rate at both ends of travel)",
    "|v|*v": "quadratic (orifice) damping: force growing with velocity squared",
    "x*|v|": "a stroke-dependent, direction-independent force while moving",
    "|v|": "a force that pushes one way whenever the damper moves (asymmetric valving, pumping)",
    "drum_order:1": "a once-per-revolution road height: an eccentric (run-out) drum or a wheel out of round",
    "drum_order:2": "a twice-per-revolution road height: an oval drum",
    "drum_order:3": "a three-per-revolution road height",
}
CHANNEL_USE = {"": "acting as a force", "sign(v)": "setting the level of a force against the motion (a friction)",
               "v": "setting a damping coefficient", "table": "scaling the whole force table (force proportional to it)"}


def meaning(term: str) -> str:
    """Words for a term; a channel term is a measured signal acting as a force."""
    if term in MEANING:
        return MEANING[term]
    for kind in ("channel:", "condition:"):
        if term.startswith(kind):
            name, times = term[len(kind):], ""
            for m in CHANNEL_USE:
                if m and name.endswith("*" + m):
                    name, times = name[: -len(m) - 1], m
            return signal_meaning(kind + name, [times])
    return "a data-driven term"


def signal_meaning(source: str, uses: list[str]) -> str:
    """Words for one channel or condition (`channel:C`, `condition:C`) in its uses: '' (alone),
    'sign(v)', 'v', 'table'."""
    kind, _, name = source.partition(":")
    what = "measured channel" if kind == "channel" else "test condition"
    why = "a signal the model does not use" if kind == "channel" else "a constant per file, from the sidecar"
    return f"the {what} {name!r} " + ", ".join(CHANNEL_USE[u] for u in uses) + f" ({why})"
