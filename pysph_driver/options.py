"""The options the Fortran core selects at run time: each by the name a case file gives it
and by the integer code the core reads (the parameters of sph_state and sph_kernels;
tests/test_core_units.py checks that the two agree).  Case validation takes its choices
from here, the engine its codes, and the SPHysics deck translator its numbers: the core
numbers the kernel, viscosity, boundary, density filter and time scheme as SPHysics v2.2's
decks do, so a deck's number is the core's code."""
from __future__ import annotations

CODES: dict[str, dict[str, int]] = {
    "physics.kernel": {"quadratic": 2, "cubic": 3, "wendland": 5, "gaussian": 1},
    "physics.viscosity": {"artificial": 1, "laminar": 2, "laminar_sps": 3},
    "physics.boundary": {"repulsive": 1, "dynamic": 2, "extrapolated": 3, "mdbc": 4},
    "physics.wall_slip": {"free_slip": 0, "no_slip": 1, "wall_velocity": 2},
    "physics.wall_pressure": {"gradient": 0, "hydrostatic": 1},
    "physics.density_filter": {"none": 0, "shepard": 1, "mls": 2},
    "physics.density_diffusion": {"none": 0, "molteni": 1, "fourtakas": 2},
    "physics.precision": {"double": 0, "mixed": 1},
    "time.scheme": {"predictor_corrector": 1, "verlet": 2, "symplectic": 3, "leapfrog": 4},
    "checks.on_escape": {"stop": 0, "drop": 1},
}


def names(option: str) -> tuple[str, ...]:
    """The names an option takes, in the order the case reference lists them."""
    return tuple(CODES[option])


def code(option: str, name: str) -> int:
    """The core's code of an option's name."""
    return CODES[option][name]


def name_of(option: str, number: int) -> str | None:
    """The name of an option's code (or of a deck's number), None when it has none."""
    return next((n for n, c in CODES[option].items() if c == number), None)
