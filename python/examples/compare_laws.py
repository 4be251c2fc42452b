"""Register a time-scaling law written in Python and compare it with TS_Hd and a constant slowdown on the LWR
pick and place: reflected mass m_u over the path progress, saved as compare_laws.png.

    pip install ./python matplotlib
    python python/examples/compare_laws.py
"""
import math
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import tsbench  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]


@tsbench.register_law("ts_hd_soft", params={"k_h": 2.0, "k_hdot": 0.5, "dead_band": 0.01})
def ts_hd_soft(x, p):
    """TS_Hd that tolerates a gap of `dead_band` kg to H_d before it slows down."""
    gap = x["h"] - x["h_d"] if math.isfinite(x["h_d"]) else 0.0
    return 1.0 - (x["k_h"] * max(gap - p["dead_band"], 0.0) + x["k_hdot"] * x["e_hdot"])


overrides = {
    "methods": ["ts_hd", "constant", "ts_hd_soft"],
    "sweeps": [],
    "variants": [],
    "scaling.laws.ts_hd_soft": {"k_h": 2.0, "k_hdot": 0.5, "dead_band": 0.01},
}
study = tsbench.Experiment.from_file(ROOT / "experiments" / "lwr_pick_place.toml", overrides=overrides).run()
fig, ax = plt.subplots(figsize=(9, 4))
for row in study.metrics():
    trace = study.trace(row["case"])
    progress = trace["segment"] - 1 + trace["sigma"]
    label = f'{row["case"].split("/")[1]}: {row["cycle_time"]:.2f} s, mean m_u {row["h_mean_sigma"]:.3f} kg'
    ax.plot(progress, trace["h"], label=label)
ax.set_xlabel("path progress (segment + σ)")
ax.set_ylabel("reflected mass m_u [kg]")
ax.legend()
fig.tight_layout()
fig.savefig("compare_laws.png", dpi=120)
print("wrote compare_laws.png")
