# §3.2: one cell in plane Poiseuille flow, 100 x 10 um, 64 points per 10 um, stationary Stokes,
# specified as the figures do: by the centre-line velocity of the cell-free flow and the
# bending constant as a multiple of k_b.  Released off-centre at y = 3 um with theta0 = 0
# (or at the centre with theta0 = 45 deg; see postprocess/poiseuille_study.py for the set of
# Figs 3.5-3.8).  u_max = 1.8 cm/s, 1 k_b: Re = 0.1 (mean velocity), Ca = 6.55.
name: poiseuille_migration
channel: {length_um: 100.0, height_um: 10.0, points_per_10um: 64}
fluid: {density_g_cm3: 1.0, viscosity_g_cm_s: 0.012}
flow: {model: stokes, drive: poiseuille, u_max_cm_s: 1.8, element: taylor_hood}
ib: {kernel: peskin4, scheme: implicit}
# dt: 2e-3 of the wall shear strain per step (wall shear rate 4 u_max/H = 7200/s)
time: {dt_ms: 2.8e-4, end_time_ms: 7.0, output_every: 250, checkpoint_every: 2500}
cells:
  - {s_star: 0.481, center_um: [50.0, 3.0], angle_deg: 0.0, k_b_multiple: 1.0}
