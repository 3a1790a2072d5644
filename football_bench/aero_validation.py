"""``football-bench validate-physics``: measured kicks flown under every aerodynamic model.

Each kick of :data:`KICKS` (launch state and what was measured, with its source) is flown from the
ground with the nominal ball (Table 3 midpoints, Tango12 drag) under each of
:data:`~football_bench.physics.AERO_MODELS` on the fast engine. The table of errors (range, apex, curl)
and an overlay plot (top and side views) go into ``docs/physics.md`` and ``docs/media``; the table sits
between :data:`BEGIN` and :data:`END` and ``tests/test_physics.py`` checks that it regenerates exactly.
"""

from __future__ import annotations

import argparse
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from football_bench.constants import REPO_ROOT
from football_bench.physics import AERO_NAMES, FlightParams, make_engine

DOC = REPO_ROOT / "docs" / "physics.md"
PLOT = REPO_ROOT / "docs" / "media" / "aero-validation.png"
BEGIN, END = "<!-- validate-physics:begin -->", "<!-- validate-physics:end -->"
_BLOCK = re.compile(re.escape(BEGIN) + r"\n.*?" + re.escape(END), re.S)


@dataclass(frozen=True)
class MeasuredKick:
    """A kick with published launch conditions and what was measured of its flight (SI units, from the ground,
    x along the kick's main direction, z up). A measurement it lacks is ``None``."""

    name: str
    source: str
    vel0_mps: tuple[float, float, float]
    omega0_radps: tuple[float, float, float]
    range_m: float
    """x where the ball lands [m]."""
    apex_m: float | None = None
    """Highest point of the ball centre [m]."""
    curl_at_x_m: float | None = None
    curl_m: float | None = None
    """Sideways deviation from the launch line (horizontal plane) when the ball passes ``x = curl_at_x_m``."""


KICKS: tuple[MeasuredKick, ...] = (
    MeasuredKick(
        "curling kick",
        "Mencke et al. 2020, Am. J. Phys. 88, 934 (as digitised in published validation data)",
        (20.0, 2.5, 4.9),
        (0.0, 0.0, 46.0),
        range_m=16.65,
        curl_at_x_m=16.35,
        curl_m=3.65,
    ),
    MeasuredKick(
        "no-spin kick",
        "Mencke et al. 2020, Am. J. Phys. 88, 934",
        (11.0, 0.0, 10.2),
        (0.0, 0.0, 0.0),
        range_m=17.73,
        apex_m=4.59,
    ),
)


@dataclass(frozen=True)
class Flown:
    """One kick flown under one model: its track ``(T, 4)`` of ``(t, x, y, z)``, and the measured quantities
    derived from it."""

    kick: MeasuredKick
    aero: str
    track: np.ndarray

    @property
    def range_m(self) -> float:
        """Where the ball lands along x [m]."""
        return float(self.track[-1, 1])

    @property
    def apex_m(self) -> float:
        """Highest point of the ball centre [m]."""
        return float(self.track[:, 3].max())

    @property
    def curl_m(self) -> float | None:
        """Sideways deviation from the launch line at the kick's measured ``x`` [m] (None: none measured)."""
        if self.kick.curl_at_x_m is None:
            return None
        return float(np.interp(self.kick.curl_at_x_m, self.track[:, 1], self.deviation_m()))

    def deviation_m(self) -> np.ndarray:
        """Sideways distance of each track point from the launch line [m] (positive to its left)."""
        vx, vy, _ = self.kick.vel0_mps
        return (self.track[:, 2] * vx - self.track[:, 1] * vy) / np.hypot(vx, vy)


def fly_all() -> list[Flown]:
    """Every kick under every model (fast engine, nominal ball)."""
    flown = []
    vel = np.array([k.vel0_mps for k in KICKS])
    omega = np.array([k.omega0_radps for k in KICKS])
    params = FlightParams.nominal(len(KICKS))
    for aero in AERO_NAMES:
        result = make_engine("fast", aero=aero).fly(np.zeros_like(vel), vel, omega, params, record=True)
        flown += [Flown(kick, aero, track) for kick, track in zip(KICKS, result.trajectories or [], strict=True)]
    return flown


def _num(x: float | None) -> str:
    return "—" if x is None else f"{x:.2f}"


def _cell(simulated: float | None, measured: float | None) -> str:
    if simulated is None or measured is None:
        return "—"
    return f"{simulated:.2f} ({simulated - measured:+.2f})"


def table(flown: list[Flown]) -> str:
    """The Markdown table: per kick and model, range, apex and curl with their errors [m]."""
    lines = [
        "| kick | model | range x [m] (error) | apex [m] (error) | curl [m] (error) |",
        "|---|---|---:|---:|---:|",
    ]
    for kick in KICKS:
        lines.append(f"| {kick.name} | **measured** | {kick.range_m:.2f} | {_num(kick.apex_m)} | {_num(kick.curl_m)} |")
        for f in (f for f in flown if f.kick is kick):
            lines.append(
                f"| {kick.name} | `{f.aero}` | {_cell(f.range_m, kick.range_m)} | {_cell(f.apex_m, kick.apex_m)} "
                f"| {_cell(f.curl_m, kick.curl_m)} |"
            )
    return "\n".join(lines)


def plot(flown: list[Flown], path: Path) -> Path:
    """Top view (deviation from the launch line) and side view (height) of each kick: the measured points
    against each model's trajectory."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(KICKS), figsize=(5.5 * len(KICKS), 6.5), squeeze=False)
    for col, kick in enumerate(KICKS):
        top, side = axes[0, col], axes[1, col]
        for f in (f for f in flown if f.kick is kick):
            top.plot(f.track[:, 1], f.deviation_m(), label=f.aero)
            side.plot(f.track[:, 1], f.track[:, 3], label=f.aero)
        if kick.curl_m is not None:
            top.plot([kick.curl_at_x_m], [kick.curl_m], "k*", ms=12, label="measured curl")
        side.plot([kick.range_m], [0.0], "kv", ms=9, label="measured landing")
        if kick.apex_m is not None:
            side.axhline(kick.apex_m, color="k", ls=":", lw=1, label="measured apex")
        top.set_title(f"{kick.name}: top view")
        top.set_ylabel("deviation from launch line [m]")
        side.set_title(f"{kick.name}: side view")
        side.set_ylabel("height [m]")
        for ax in (top, side):
            ax.set_xlabel("x [m]")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def block(flown: list[Flown]) -> str:
    """The generated block of ``docs/physics.md``, markers included."""
    return f"{BEGIN}\n{table(flown)}\n{END}"


def write_doc(flown: list[Flown], doc: Path = DOC) -> Path:
    """Replace the generated block of ``doc`` with a fresh one (the block must exist)."""
    text = doc.read_text()
    if not _BLOCK.search(text):
        raise ValueError(f"{doc} has no {BEGIN} ... {END} block to regenerate.")
    doc.write_text(_BLOCK.sub(lambda _: block(flown), text))
    return doc


def doc_block(doc: Path = DOC) -> str | None:
    """The generated block as it stands in ``doc`` (``None`` if it has none)."""
    match = _BLOCK.search(doc.read_text())
    return match.group(0) if match else None


def _run(args: argparse.Namespace) -> int:
    flown = fly_all()
    print(table(flown))
    if args.write:
        if not DOC.is_file():
            print(f"football-bench: error: --write needs the repository checkout ({DOC} is missing).", file=sys.stderr)
            return 1
        print(f"table written to {write_doc(flown)}")
        print(f"plot written to {plot(flown, PLOT)}")
    return 0


def add_validate_physics_parser(sub: argparse._SubParsersAction) -> None:
    """The ``validate-physics`` subcommand."""
    parser = sub.add_parser(
        "validate-physics", help="fly measured kicks under every aerodynamic model; print the errors (docs/physics.md)"
    )
    parser.add_argument("--write", action="store_true", help=f"also rewrite the table in {DOC.name} and {PLOT.name}")
    parser.set_defaults(run=_run)
