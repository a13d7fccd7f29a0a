"""Small helpers the chapter modules of the report share: Poiseuille time steps from the wall
strain, figures, the demo cell's overrides."""

from __future__ import annotations

from pathlib import Path

from fem_rbc import units

DEMO = "demo_shear.yaml"  # s* 0.7, 28 x 14 um, 40 points per 10 um, 500/s, dt 5 us


def wall_shear_rate_per_us(u_max_cm_s: float, H_um: float = 10.0) -> float:
    """G = 4 u_max / H in 1/us (code units) for u_max in cm/s (§3.2)."""
    return units.poiseuille_wall_shear_rate(units.from_cgs(u_max_cm_s, "velocity"), H_um)


def poiseuille_time_sets(u_max_cm_s: float, strain_per_step: float, wall_strain: float,
                         output_every: int, H_um: float = 10.0) -> list[str]:
    """--set values of the time section: dt = strain_per_step / G, the end time a whole number
    of steps covering ``wall_strain`` units of wall strain G t."""
    dt_ms = strain_per_step / wall_shear_rate_per_us(u_max_cm_s, H_um) * 1e-3
    n = max(1, round(wall_strain / strain_per_step))
    return [f"time.dt_ms={dt_ms:.12e}", f"time.end_time_ms={n * dt_ms:.12e}",
            f"time.output_every={output_every}"]


def figure(ncols: int = 1, width: float = 5.0, height: float = 3.6):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, ncols, figsize=(width * ncols, height), squeeze=False)
    return fig, list(axes[0])


def save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
