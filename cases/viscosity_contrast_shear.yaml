# §5.1 (Figs 5.2-5.3): a cell with a viscous cytoplasm (lambda = mu_in/mu_out) tank-treading in
# shear flow at 500/s, alone at the centre of the channel.  The dissertation's domain is
# 30 x 50 um at 64 points per 10 um; this case is 30 x 30 um at 40 points (its Green's table
# would be 1.3 GB at 30 x 50 / 64: 30 x 30 / 40 keeps it at 110 MB; the wall is 12 um from the
# cell either way, R0/w = 0.19).  Stationary Stokes, the contrast by scheme 2.77 (constant_lhs)
# under the large-step coupling at 0.005 strain per step (the coupling's edge at lambda = 5 is
# 0.04-0.08, tests/test_viscosity_run.py).  postprocess/viscosity_contrast_study.py sweeps
# s* = 0.481 ... 0.9 and lambda = 1 ... 10, until steady or 15 units of strain; with
# --ppu 64 --height-um 50 it runs the dissertation's domain and grid (physics fixed).
name: viscosity_contrast_shear
channel: {length_um: 30.0, height_um: 30.0, points_per_10um: 40}
fluid: {density_g_cm3: 1.0, viscosity_g_cm_s: 0.012, viscosity_ratio: 5.0,
        viscosity_scheme: constant_lhs}
flow: {model: stokes, drive: shear, shear_rate_per_s: 500.0, element: taylor_hood}
ib: {kernel: peskin4, scheme: implicit}
time: {dt_ms: 1.0e-2, end_time_ms: 30.0, output_every: 20, checkpoint_every: 1000,
       stop_when_steady: true, steady_window_strain: 1.0, steady_tol_deg: 0.1}
output: {fields: false}
cells:
  - {s_star: 0.7, center_um: [15.0, 15.0], angle_deg: 30.0}
