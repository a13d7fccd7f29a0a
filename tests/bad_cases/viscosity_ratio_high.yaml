# expect: fluid.viscosity_ratio: 25.0 is out of range; expected a number in [0.1, 20.0]
# poiseuille_flow, lambda = 25 (beyond the studied range)
name: poiseuille_flow
channel: {length_um: 100.0, height_um: 10.0, points_per_10um: 64}
fluid: {density_g_cm3: 1.0, viscosity_g_cm_s: 0.012, viscosity_ratio: 25.0}
flow: {model: unsteady_stokes, drive: poiseuille, u_max_cm_s: 1.8, element: taylor_hood,
       initial: rest}
time: {dt_ms: 0.001, end_time_ms: 0.1, output_every: 10}
