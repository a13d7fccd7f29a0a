# expect: flow.solver: 'gmres' is not allowed; expected one of fast, mumps, fieldsplit, iterative
# demo_shear
name: demo_shear
channel: {length_um: 28.0, height_um: 14.0, points_per_10um: 40}
fluid: {density_g_cm3: 1.0, viscosity_g_cm_s: 0.012}
flow: {model: stokes, drive: shear, shear_rate_per_s: 5000.0, element: taylor_hood, solver: gmres}
time: {dt_ms: 2.0e-5, end_time_ms: 2.0, output_every: 200, checkpoint_every: 2000,
       stop_when_steady: true, steady_window_strain: 1.0, steady_tol_deg: 0.2}
cells:
  - {s_star: 0.7, center_um: [14.0, 7.0], angle_deg: 30.0}
