# §3.2, Navier-Stokes against stationary Stokes (Figs 3.7-3.10): one cell in plane Poiseuille
# flow, 100 x 10 um, 64 points per 10 um, implicit IB, Taylor-Hood, as
# cases/poiseuille_migration.yaml but at the larger step both models can afford: 0.01 of the
# wall shear strain per step (wall shear rate 4 u_max/H = 7200/s at 1.8 cm/s; dt = 1.389 us).
# Run both models from this file at the same dt and grid:
#   --set flow.model=stokes          (the default here)
#   --set flow.model=navier_stokes   (incremental splitting; starts from the cell-free
#                                     parabolic flow, flow.initial: steady, as §3.2 does)
# Released off-centre at y = 3 um with theta0 = 0.  u_max = 1.8 cm/s, 1 k_b: Re = 0.1 (mean
# velocity), Ca = 6.55.  20 units of wall strain = 2.78 ms = 2000 steps.
# postprocess/poiseuille_ns_study.py runs the set of configurations and plots them.
name: poiseuille_ns_vs_stokes
channel: {length_um: 100.0, height_um: 10.0, points_per_10um: 64}
fluid: {density_g_cm3: 1.0, viscosity_g_cm_s: 0.012}
flow: {model: stokes, drive: poiseuille, u_max_cm_s: 1.8, element: taylor_hood,
       initial: steady, splitting: incremental}
ib: {kernel: peskin4, scheme: implicit}
time: {dt_ms: 1.388889e-3, end_time_ms: 2.777778, output_every: 25, checkpoint_every: 500}
output: {fields: false}
cells:
  - {s_star: 0.481, center_um: [50.0, 3.0], angle_deg: 0.0, k_b_multiple: 1.0}
