"""Per-flight physical parameters (paper Table 3) and their seeded sampling."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from football_bench.physics import constants as C

# Column layout of the packed parameter array the compiled kernels read.
P_RHO, P_MASS, P_RADIUS = 0, 1, 2
P_DRAG = 3  # the eight Table 2 coefficients follow, in DRAG_COEFF_NAMES order
N_PACKED = P_DRAG + len(C.DRAG_COEFF_NAMES)


@dataclass(frozen=True)
class FlightParams:
    """The uncertain parameters of ``n`` flights, one entry per flight.

    Attributes:
        air_density_kgpm3: rho [kg/m^3]; 0 turns all aerodynamics off (a vacuum flight).
        mass_kg: ball mass m [kg].
        radius_m: ball radius r [m].
        ball_type: row of Table 2 (0 Tango12, 1 Teamgeist, 2 Brazuca).
    """

    air_density_kgpm3: np.ndarray
    mass_kg: np.ndarray
    radius_m: np.ndarray
    ball_type: np.ndarray

    def __post_init__(self) -> None:
        n = len(self)
        for name in ("air_density_kgpm3", "mass_kg", "radius_m", "ball_type"):
            arr = np.asarray(getattr(self, name))
            if arr.shape != (n,):
                raise ValueError(f"FlightParams.{name} has shape {arr.shape}; expected ({n},).")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"FlightParams.{name} contains NaN or inf; pass finite values.")
        if np.any(np.asarray(self.air_density_kgpm3) < 0):
            raise ValueError("FlightParams.air_density_kgpm3 must be >= 0 (0 means vacuum).")
        if np.any(np.asarray(self.mass_kg) <= 0) or np.any(np.asarray(self.radius_m) <= 0):
            raise ValueError("FlightParams.mass_kg and radius_m must be > 0.")
        types = np.asarray(self.ball_type)
        if np.any((types < 0) | (types >= len(C.BALL_NAMES))) or np.any(types != np.round(types)):
            raise ValueError(
                f"FlightParams.ball_type must be integers in [0, {len(C.BALL_NAMES) - 1}] ({', '.join(C.BALL_NAMES)})."
            )

    def __len__(self) -> int:
        return int(np.asarray(self.mass_kg).shape[0])

    def __getitem__(self, index: slice | np.ndarray) -> FlightParams:
        return FlightParams(
            np.asarray(self.air_density_kgpm3)[index],
            np.asarray(self.mass_kg)[index],
            np.asarray(self.radius_m)[index],
            np.asarray(self.ball_type)[index],
        )

    @classmethod
    def nominal(cls, n: int, *, ball_type: int = 0, air_density_kgpm3: float | None = None) -> FlightParams:
        """``n`` flights of the Table 3 midpoint ball (deterministic)."""
        rho = C.NOMINAL_AIR_DENSITY_KGPM3 if air_density_kgpm3 is None else air_density_kgpm3
        return cls(
            np.full(n, rho),
            np.full(n, C.NOMINAL_MASS_KG),
            np.full(n, C.NOMINAL_RADIUS_M),
            np.full(n, ball_type, dtype=np.int64),
        )

    @classmethod
    def sample(cls, rng: np.random.Generator, n: int) -> FlightParams:
        """Draw ``n`` independent flights' parameters uniformly from Table 3 and Table 2."""
        return cls(
            rng.uniform(*C.AIR_DENSITY_RANGE_KGPM3, size=n),
            rng.uniform(*C.MASS_RANGE_KG, size=n),
            rng.uniform(*C.RADIUS_RANGE_M, size=n),
            rng.integers(0, len(C.BALL_NAMES), size=n),
        )

    def repeat(self, k: int) -> FlightParams:
        """Each flight's parameters repeated ``k`` times in a row (for tiling kicks)."""
        return FlightParams(
            np.repeat(self.air_density_kgpm3, k),
            np.repeat(self.mass_kg, k),
            np.repeat(self.radius_m, k),
            np.repeat(self.ball_type, k),
        )

    def packed(self) -> np.ndarray:
        """The ``(n, N_PACKED)`` float64 array the compiled force law reads."""
        out = np.empty((len(self), N_PACKED))
        out[:, P_RHO] = self.air_density_kgpm3
        out[:, P_MASS] = self.mass_kg
        out[:, P_RADIUS] = self.radius_m
        out[:, P_DRAG:] = C.DRAG_COEFFS[np.asarray(self.ball_type, dtype=np.int64)]
        return out

    def as_dict(self) -> dict[str, np.ndarray]:
        """Plain arrays, for ``info`` dictionaries and result files."""
        return {
            "air_density_kgpm3": np.asarray(self.air_density_kgpm3),
            "mass_kg": np.asarray(self.mass_kg),
            "radius_m": np.asarray(self.radius_m),
            "ball_type": np.asarray(self.ball_type),
        }
