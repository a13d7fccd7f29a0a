# §3.3 (Figs 3.16-3.19): a stiff cell (100 k_b) in plane Poiseuille flow, 100 x 10 um,
# 64 points per 10 um, implicit IB, Taylor-Hood, u_max = 54 cm/s (Re = 3 with the mean
# velocity, Ca = 1.97 by the formula of fem_rbc.units; Fig 3.19).  The elliptical cell
# (s* = 0.9) is said to snake under Navier-Stokes (no damping of the centroid oscillation)
# and to damp to the centre line under Stokes; the biconcave one (s* = 0.481) damps in both.
# Run both models from this file at the same dt and grid:
#   --set flow.model=stokes          (the default here)
#   --set flow.model=navier_stokes   (incremental splitting, from the cell-free parabolic flow)
# dt: 0.04 of the wall shear strain per step (wall shear rate 4 u_max/H = 2.16e5/s,
# dt = 0.185 us); the advection CFL dt |U|/h = 0.64 gives Q = 2 sub-steps (cfl 0.5).
# Released off-centre at y = 3 um, theta0 = 0.  end_time: 250 units of wall strain (1.157 ms,
# 6250 steps).
# postprocess/poiseuille_snaking_study.py runs the four runs and measures the oscillation.
name: poiseuille_stiff_snaking
channel: {length_um: 100.0, height_um: 10.0, points_per_10um: 64}
fluid: {density_g_cm3: 1.0, viscosity_g_cm_s: 0.012}
flow: {model: stokes, drive: poiseuille, u_max_cm_s: 54.0, element: taylor_hood,
       initial: steady, splitting: incremental}
ib: {kernel: peskin4, scheme: implicit}
time: {dt_ms: 1.851852e-4, end_time_ms: 1.157407, output_every: 10, checkpoint_every: 500}
output: {fields: false}
cells:
  - {s_star: 0.9, center_um: [50.0, 3.0], angle_deg: 0.0, k_b_multiple: 100.0}
