"""The time loop of one case: scene -> stepper -> writers, with progress, checkpoints, guards.

Outputs (folder DIR):
  config.yaml   the resolved case (every default filled in)
  summary.json  dofs, timings per sub-step, dimensionless groups, steady angle, status
  fluid.xdmf    velocity and pressure (P1) time series, for ParaView
  cells.csv     per output step and cell: step, t (ms), strain, xc, yc (um), theta_deg,
                area (um^2), perimeter (um), taylor_D, max_strain, phase_deg
  membranes.xdmf  membrane polylines (time series), for ParaView
  checkpoint.npz  the state to resume from (written atomically)
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mpi4py import MPI

from fem_rbc import config as cfgmod
from fem_rbc import scene
from fem_rbc.analysis.steady import detect_steady
from fem_rbc.flow.spaces import make_spaces
from fem_rbc.flow.stokes import StokesParams, StokesSolver
from fem_rbc.io.checkpoint import load_checkpoint, save_checkpoint
from fem_rbc.io.fields import FluidWriter, write_membrane_xdmf
from fem_rbc.io.progress import Progress
from fem_rbc.io.run_folder import CsvSeries, RunFolder
from fem_rbc.membrane import diagnostics as dg
from fem_rbc.stepper import CellState, FlowState, Guards, IBStepper, UnstableError

CELL_COLUMNS = ["step", "t", "strain", "cell", "xc", "yc", "theta_deg", "area", "perimeter",
                "taylor_D", "max_strain", "phase_deg"]


@dataclass
class RunResult:
    status: str  # "finished", "steady", "unstable"
    summary: dict = field(default_factory=dict)
    message: str = ""


def cell_rows(flow: FlowState, cells: CellState, strain_rate: float) -> list[list]:
    X = cells.X
    c = dg.centroid(X)
    th = dg.inclination_deg(X)
    a, per = dg.area(X), dg.perimeter(X)
    D = dg.taylor_deformation(X)
    ms = dg.max_spring_strain(X, cells.params.l0)
    ph = dg.tank_treading_phase_deg(X)
    t_ms = flow.t * 1e-3
    return [[flow.step, t_ms, flow.t * strain_rate, k, c[k, 0], c[k, 1], th[k], a[k], per[k],
             D[k], ms[k], ph[k]] for k in range(len(X))]


def run_case(cfg: cfgmod.CaseConfig, out: str | Path, mode: str = "new",
             comm: MPI.Comm = MPI.COMM_WORLD, stream=None) -> RunResult:
    """Run `cfg`, writing into `out`.  mode: "new", "overwrite" or "resume"; progress goes to
    `stream` (default: the current sys.stdout)."""
    stream = sys.stdout if stream is None else stream
    wall0 = time.perf_counter()
    ph = scene.physics(cfg)
    groups = scene.dimensionless_groups(cfg, ph)
    cells0 = scene.build_cells(cfg)  # may raise ConfigError before anything is written
    folder = RunFolder(out, mode, comm)
    root = comm.rank == 0
    log = Progress(stream if root else None, total=ph.n_steps)
    log.line(f"fem_rbc: case {cfg.name!r}  " + "  ".join(
        f"{k}={v:.4g}" for k, v in groups.items() if v is not None))

    t0 = time.perf_counter()
    spaces = make_spaces(scene.grid_of(cfg), cfg.flow.element, comm)
    stokes = StokesSolver(spaces, StokesParams(
        mu=ph.mu, rho=ph.rho, alpha=ph.alpha, dt=ph.dt, u_bottom=ph.u_bottom, u_top=ph.u_top,
        body_force=(ph.f_x, 0.0), solver=cfg.flow.solver), comm)
    setup_s = time.perf_counter() - t0
    h = spaces.grid.h
    stepper = IBStepper(stokes, ph.dt, cfg.ib.kernel, cfg.ib.scheme,
                        Guards(cfg.output.max_strain, cfg.output.max_area_change, h))
    log.line(f"  mesh {spaces.grid.nx}x{spaces.grid.ny} lattice, {cfg.flow.element}, "
             f"{stokes.n_ur + stokes.n_pr if root else 0} unknowns, set-up {setup_s:.2f} s; "
             f"{ph.n_steps} steps of dt = {ph.dt:.4g} us")

    resume = mode == "resume" and folder.file("checkpoint.npz").exists()
    cells = None if cells0 is None else CellState(cells0.X, cells0.params)
    history_t, history_theta = [], []
    if resume:
        ck = load_checkpoint(folder.file("checkpoint.npz"))
        flow = FlowState(float(ck["t"]), int(ck["step"]), ck["u"], ck["p"])
        if cells is not None:
            cells = CellState(ck["X"], cells.params, ck["area0"])
        history_t, history_theta = list(ck["hist_t"]), list(ck["hist_theta"])
        log.line(f"  resuming from step {flow.step} (t = {flow.t:.6g} us)")
    else:
        u0 = None
        if ph.alpha == 1 and cfg.flow.initial == "steady":
            u0 = StokesSolver(spaces, StokesParams(
                mu=ph.mu, u_bottom=ph.u_bottom, u_top=ph.u_top, body_force=(ph.f_x, 0.0)),
                comm).solve()[0]
        flow = stepper.initial_flow(cells, u0)
    folder.write_config(cfgmod.to_dict(cfg))

    writer = FluidWriter(folder.file("fluid.xdmf"), spaces, comm, append=resume) \
        if cfg.output.fields else None
    csv = CsvSeries(folder.file("cells.csv"), CELL_COLUMNS, comm,
                    resume_step=flow.step if resume else None) if cells is not None else None
    frames = [f for f in _read_frames(folder) if f[0] <= flow.t * (1 + 1e-12)] if resume else []

    def output(fl: FlowState, ce: CellState | None) -> None:
        fl = stepper.refresh(fl, ce)
        if writer is not None:
            writer.write(fl.u, fl.p, fl.t)
        if ce is not None:
            csv.write(cell_rows(fl, ce, ph.shear_rate))
            frames.append((fl.t, ce.X.copy()))

    def checkpoint(fl: FlowState, ce: CellState | None) -> None:
        if root and frames:
            write_membrane_xdmf(folder.file("membranes.xdmf"), frames)
            np.save(folder.file("frames.npy"), np.array([x for _, x in frames]))
            np.save(folder.file("frames_t.npy"), np.array([t for t, _ in frames]))
        if root:
            save_checkpoint(folder.file("checkpoint.npz"), t=fl.t, step=fl.step, u=fl.u, p=fl.p,
                            X=None if ce is None else ce.X,
                            area0=None if ce is None else ce.area0, dt=ph.dt,
                            hist_t=np.array(history_t), hist_theta=np.array(history_theta))

    summary = {"case": cfg.name, "status": "running", "groups": groups,
               "n_unknowns": stokes.n_ur + stokes.n_pr if root else None,
               "n_velocity_dofs": spaces.n_u, "n_pressure_dofs": spaces.n_p,
               "element": cfg.flow.element, "dt_us": ph.dt, "setup_s": setup_s,
               "mpi_ranks": comm.size}
    folder.write_summary(summary)
    if not resume:
        output(flow, cells)
        checkpoint(flow, cells)
    status, message = "finished", ""
    steady = None
    loop0 = time.perf_counter()
    start_step = flow.step
    try:
        while flow.step < ph.n_steps:
            if cells is None:
                flow = stepper.step_flow_only(flow)
            else:
                flow, cells = stepper.step(flow, cells)
            n = flow.step
            if n % cfg.time.output_every == 0 or n == ph.n_steps:
                t_out = time.perf_counter()
                output(flow, cells)
                if cells is not None:
                    history_t.append(flow.t)
                    history_theta.append(float(dg.inclination_deg(cells.X[0])))
                stepper.timings["output"] += time.perf_counter() - t_out
                info = {}
                if cells is not None:
                    c = dg.centroid(cells.X[0])
                    info = {"theta": history_theta[-1], "xc": c[0], "yc": c[1]}
                log.update(n, flow.t, info)
                if (cfg.time.stop_when_steady and cells is not None and ph.shear_rate > 0
                        and len(history_t) >= 2):
                    steady = detect_steady(history_t, history_theta, ph.shear_rate,
                                           cfg.time.steady_window_strain, cfg.time.steady_tol_deg)
                    if steady.steady:
                        status = "steady"
                        break
            if n % cfg.time.checkpoint_every == 0:
                checkpoint(flow, cells)
    except UnstableError as exc:
        status = "unstable"
        if cfg.ib.scheme == "implicit":
            cause = (f"dt = {ph.dt:.3g} us moves the membrane by {ph.dt * ph.shear_rate:.3g} "
                     "strain per step; reduce time.dt_ms")
        else:
            cause = (f"dt = {ph.dt:.3g} us is above the explicit coupling limit (measured "
                     f"~{stable_dt_estimate(cfg):.3g} us for this membrane and grid, "
                     "benchmarks/results/stability.jsonl); reduce time.dt_ms or use "
                     "ib.scheme: implicit")
        message = (f"unstable at {exc}. Likely cause: {cause}; last good state kept in "
                   "checkpoint.npz")
    except BaseException as exc:  # crash or Ctrl-C: say so, keep what was written
        summary.update(status="crashed", message=f"{type(exc).__name__}: {exc}",
                       steps=flow.step, t_us=flow.t)
        folder.write_summary(summary)
        raise
    finally:
        if writer is not None:
            writer.close()
        if csv is not None:
            csv.close()
    log.done()
    if status != "unstable":
        checkpoint(flow, cells)
    steps_done = flow.step - start_step
    loop_s = time.perf_counter() - loop0
    if cells is not None and len(history_t) >= 2 and steady is None and ph.shear_rate > 0:
        steady = detect_steady(history_t, history_theta, ph.shear_rate,
                               cfg.time.steady_window_strain, cfg.time.steady_tol_deg)
    flow = stepper.refresh(flow, cells)
    summary.update(flow_summary(cfg, ph, spaces, flow))
    if root:  # the final velocity on the lattice, for re-plotting without dolfinx
        lat = stokes.lattice_velocity(flow.u).reshape(spaces.grid.ny + 1, spaces.grid.nx, 2)
        np.savez(folder.file("fluid_lattice.npz"), u=lat, h=h, t=flow.t)
    summary.update({
        "status": status, "message": message, "steps": flow.step, "t_us": flow.t,
        "strain": flow.t * ph.shear_rate, "wall_time_s": time.perf_counter() - wall0,
        "time_per_step_s": loop_s / max(steps_done, 1),
        "time_per_step_parts_s": {k: v / max(steps_done, 1) for k, v in stepper.timings.items()},
        "stokes_setup_s": stokes.timings,
        "steady": bool(steady.steady) if steady is not None else False,
        "steady_angle_deg": steady.angle_deg if steady is not None and steady.steady else None,
        "final_angle_deg": history_theta[-1] if history_theta else None,
    })
    if cells is not None:
        summary["area_drift"] = float(np.max(np.abs(dg.area(cells.X) / cells.area0 - 1)))
    folder.write_summary(summary)
    return RunResult(status, summary, message)


def flow_summary(cfg, ph: scene.Physics, spaces, flow: FlowState) -> dict:
    """u_max and flow rate of the final field against the analytic cell-free drive."""
    ux = flow.u[0::2]
    H, L = cfg.channel.height_um, cfg.channel.length_um
    y = spaces.u_nodes[:, 1]
    # flow rate through x = 0: Simpson's rule over the lattice column (uniform, ny even; exact
    # for the Taylor-Hood P2 profile in y)
    from scipy.integrate import simpson

    col = np.isclose(spaces.u_nodes[:, 0], 0.0)
    order = np.argsort(y[col])
    q = float(simpson(ux[col][order], x=y[col][order]))
    if cfg.flow.drive == "poiseuille":
        u_exact, q_exact = ph.u_ref, 2.0 / 3.0 * ph.u_ref * H
    elif cfg.flow.drive == "shear":
        u_exact, q_exact = ph.u_ref, 0.0
    else:
        u_exact, q_exact = 0.0, 0.0
    return {"u_max": float(np.abs(ux).max()), "u_max_exact": u_exact, "flow_rate": q,
            "flow_rate_exact": q_exact, "units": "um, us, pg (velocity um/us = m/s)",
            "u_max_cm_s": float(np.abs(ux).max()) * 100, "channel_um": [L, H]}


def stable_dt_estimate(cfg) -> float:
    """Explicit-coupling (euler) step limit [us], from the bisection in benchmarks/stability.py.

    Measured for the §3.1 shear cell (k_l = 50, k_s = 1e4 code units, mu = 1.2) with peskin4:
    0.0387 us at h = 0.25 um and 0.0224 us at h = 0.125 um, i.e. dt_max ~ h^0.79; roma3 gives
    0.53x.  Scaled linearly with mu and 1/k_l.  The implicit scheme has no such limit.
    """
    h = 10.0 / cfg.channel.points_per_10um
    mu = cfg.fluid.viscosity_g_cm_s * 100
    k_l = max((c.k_l_multiple for c in cfg.cells), default=1.0)
    kernel = {"roma3": 0.53}.get(cfg.ib.kernel, 1.0)
    return 0.0387 * (h / 0.25) ** 0.79 * (mu / 1.2) / k_l * kernel


def _read_frames(folder: RunFolder) -> list:
    f, ft = folder.file("frames.npy"), folder.file("frames_t.npy")
    if not (f.exists() and ft.exists()):
        return []
    return list(zip(np.load(ft).tolist(), np.load(f)))
