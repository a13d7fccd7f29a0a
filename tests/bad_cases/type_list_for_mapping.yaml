# expect: fluid: expected a mapping of keys, got list
# poiseuille_flow, a list where the fluid section goes
name: poiseuille_flow
channel: {length_um: 100.0, height_um: 10.0, points_per_10um: 64}
fluid: [1.0, 0.012]
flow: {model: unsteady_stokes, drive: poiseuille, u_max_cm_s: 1.8, element: taylor_hood,
       initial: rest}
time: {dt_ms: 0.001, end_time_ms: 0.1, output_every: 10}
