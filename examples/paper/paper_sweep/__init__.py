"""Parameter sweeps of the FullCar FMU (FMPy + Dask), the paper's figures 2-11
and a claim-by-claim report.  See examples/paper/README.md."""

CORNERS = ("fl", "fr", "rl", "rr")

PAPER_STATS = ["z_s_max", "phi_max", "theta_max", "z_u_max_fl", "z_u_max_fr",
               "z_u_max_rl", "z_u_max_rr", "a_z_s_rms"]
"""The FMU's permanent-regime statistics outputs (SPEC 1.6): the paper's figures."""

TIRE_STATS = [f"tire_load_min_{c}" for c in CORNERS] + [f"airborne_time_{c}" for c in CORNERS]
"""Tire loads over the window (SPEC 1.7): the smallest total load, and the
seconds without load (0 unless tire_contact = 1)."""

RIDE_STATS = (["a_z_s_wrms"] + [f"f_tire_dyn_rms_{c}" for c in CORNERS]
              + [f"defl_max_{c}" for c in CORNERS])
"""Ride metrics over the window (SPEC 1.8): W_k-weighted comfort, road
holding, suspension travel used (0 when ride_metrics = false)."""

STATS = PAPER_STATS + TIRE_STATS + RIDE_STATS
"""The statistics a sweep collects by default, in the column order of
results.csv: the paper's eight first, as before the others existed."""

STAT_GROUPS = {"paper": PAPER_STATS, "tires": TIRE_STATS, "ride": RIDE_STATS, "all": STATS}
"""Names that --stats accepts for a whole group."""
