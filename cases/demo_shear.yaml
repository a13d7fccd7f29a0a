# Small default demo: one s* = 0.7 cell tank-treading in shear at the dissertation's shear rate
# (500/s, Ca = 0.455, confinement R0/w = 0.4), on a short periodic channel (28 um) and a coarse
# grid, with the linearly implicit coupling so that it reaches a steady angle in about a minute
# (dt = 5e-3 ms = 2.5e-3 strain per step: the same steady angle as 2e-3 ms to 1e-3 deg,
# benchmarks/results/speed_accuracy.jsonl).
# cases/shear_tanktreading.yaml is the full §3.1 set-up.
name: demo_shear
channel: {length_um: 28.0, height_um: 14.0, points_per_10um: 40}
fluid: {density_g_cm3: 1.0, viscosity_g_cm_s: 0.012}
flow: {model: stokes, drive: shear, shear_rate_per_s: 500.0, element: taylor_hood}
ib: {kernel: peskin4, scheme: implicit}
time: {dt_ms: 5.0e-3, end_time_ms: 20.0, output_every: 100, checkpoint_every: 500,
       stop_when_steady: true, steady_window_strain: 1.0, steady_tol_deg: 0.1}
cells:
  - {s_star: 0.7, center_um: [14.0, 7.0], angle_deg: 30.0}
