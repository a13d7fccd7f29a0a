# §3.1 shear validation: one s* = 0.7 cell at the centre of the 112 x 14 um channel (confinement
# R0/w = 0.4), 80 points per 10 um, shear rate 500/s (Ca = 0.455), lambda = 1, stationary Stokes.
# The dissertation steps explicitly with dt = 1e-5 ms; the linearly implicit coupling
# (ib.scheme: implicit) is stable far beyond the explicit limit: dt = 5e-3 ms is 2.5e-3 strain
# per step and gives the steady angle of dt = 2e-3 ms to 1e-3 deg (benchmarks/results/
# speed_accuracy.jsonl); the explicit limit at this grid is 2.2e-5 ms (stability.jsonl).
name: shear_tanktreading
channel: {length_um: 112.0, height_um: 14.0, points_per_10um: 80}
fluid: {density_g_cm3: 1.0, viscosity_g_cm_s: 0.012}
flow: {model: stokes, drive: shear, shear_rate_per_s: 500.0, element: taylor_hood}
ib: {kernel: peskin4, scheme: implicit}
time: {dt_ms: 5.0e-3, end_time_ms: 30.0, output_every: 100, checkpoint_every: 500,
       stop_when_steady: true, steady_window_strain: 1.0, steady_tol_deg: 0.1}
cells:
  - {s_star: 0.7, center_um: [56.0, 7.0], angle_deg: 30.0}
