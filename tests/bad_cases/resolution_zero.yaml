# expect: channel.points_per_10um: 0 is out of range
# poiseuille_flow, resolution = 0
name: poiseuille_flow
channel: {length_um: 100.0, height_um: 10.0, points_per_10um: 0}
fluid: {density_g_cm3: 1.0, viscosity_g_cm_s: 0.012}
flow: {model: unsteady_stokes, drive: poiseuille, u_max_cm_s: 1.8, element: taylor_hood,
       initial: rest}
time: {dt_ms: 0.001, end_time_ms: 0.1, output_every: 10}
