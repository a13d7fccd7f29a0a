# Simple shear (Couette) flow, no cells: the wider channel of §3.1.
name: couette_flow
channel: {length_um: 112.0, height_um: 14.0, points_per_10um: 80}
fluid: {density_g_cm3: 1.0, viscosity_g_cm_s: 0.012}
flow: {model: stokes, drive: shear, shear_rate_per_s: 500.0, element: taylor_hood}
time: {dt_ms: 0.001, end_time_ms: 0.001, output_every: 1}
