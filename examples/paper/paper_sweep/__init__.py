"""Parameter sweeps of the FullCar FMU (FMPy + Dask), the paper's figures 2-11
and a claim-by-claim report.  See examples/paper/README.md."""

STATS = ["z_s_max", "phi_max", "theta_max", "z_u_max_fl", "z_u_max_fr",
         "z_u_max_rl", "z_u_max_rr", "a_z_s_rms"]
"""The FMU's permanent-regime statistics outputs (SPEC 1.6)."""
