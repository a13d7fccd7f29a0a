# §3.1 shear validation: one s* = 0.7 cell, confinement R0/w = 0.4 (H = 14 um), shear rate
# 500/s, Ca = 0.455, lambda = 1.  The dissertation uses a 112 um long channel at 80 points per
# 10 um and dt = 1e-5 ms; here a 28 um periodic length (4 cell diameters between images) and
# 40 points per 10 um keep a run to hours instead of days; dt = 2e-5 ms is near the measured
# explicit limit at this grid (benchmarks/results/stability.jsonl).
name: shear_tanktreading
channel: {length_um: 28.0, height_um: 14.0, points_per_10um: 40}
fluid: {density_g_cm3: 1.0, viscosity_g_cm_s: 0.012}
flow: {model: stokes, drive: shear, shear_rate_per_s: 500.0, element: taylor_hood}
time: {dt_ms: 2.0e-5, end_time_ms: 20.0, output_every: 500, checkpoint_every: 5000,
       stop_when_steady: true, steady_window_strain: 1.0, steady_tol_deg: 0.2}
cells:
  - {s_star: 0.7, center_um: [14.0, 7.0], angle_deg: 30.0}
