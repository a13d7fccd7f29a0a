# expect: output.max_strain: this key moved; write it as guards.max_strain
# demo_shear, an old case file with the guard in the output section
name: demo_shear
channel: {length_um: 28.0, height_um: 14.0, points_per_10um: 40}
fluid: {density_g_cm3: 1.0, viscosity_g_cm_s: 0.012}
flow: {model: stokes, drive: shear, shear_rate_per_s: 5000.0, element: taylor_hood}
time: {dt_ms: 2.0e-5, end_time_ms: 2.0, output_every: 200, checkpoint_every: 2000,
       stop_when_steady: true, steady_window_strain: 1.0, steady_tol_deg: 0.2}
output: {fields: true, max_strain: 0.4}
cells:
  - {s_star: 0.7, center_um: [14.0, 7.0], angle_deg: 30.0}
