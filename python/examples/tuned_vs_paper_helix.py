"""Tune the SMC gains, then fly the paper's helix with the paper's gains and with the tuned ones,
and plot both against the reference. Usage: python3 tuned_vs_paper_helix.py [OUT.png]"""
import sys

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt

import quadsmc

out_png = sys.argv[1] if len(sys.argv) > 1 else "tuned_vs_paper_helix.png"

# A short tuning job given as a dict (the schema of a tuning YAML file): four outer-loop gains,
# trained on the helix and circle, checked on a held-out wider helix. Budgets, not time, end the search.
config = {
    "schema": "quadsmc.tuning/1",
    "name": "python_example",
    "start_gains": "paper_smc",
    "parameters": [
        {"gain": "outer.c", "axes": "xy", "lower": 0.2, "upper": 10},
        {"gain": "outer.k", "axes": "xy", "lower": 0.2, "upper": 10},
        {"gain": "outer.c", "axes": "z", "lower": 0.2, "upper": 10},
        {"gain": "outer.k", "axes": "z", "lower": 0.2, "upper": 10},
    ],
    "training": {"trajectories": [{"scenario": "helix", "duration_s": 10}, {"scenario": "circle", "duration_s": 10}]},
    "validation": {"trajectories": [{"name": "helix_wide", "duration_s": 10,
                                     "trajectory": {"type": "helix", "radius_m": 1.5, "omega_radps": 0.7,
                                                    "z0_m": 2.0, "climb_mps": -0.05, "yaw_rate_radps": 1.0},
                                     "initial_position_m": [1.0, 0.0, 1.5]}]},
    "constraints": {"max_tilt_deg": 35, "max_thrust_ratio": 2.5},
    "search": {"seed": 1, "stages": [{"algorithm": "LN_SBPLX", "max_evaluations": 60}]},
    "report": {"sensitivity": False, "plots": False},
}


def show(evaluations, best_cost, elapsed_s):
    print(f"\rtune: {evaluations} evaluations, best cost {best_cost:.4g}", end="", flush=True)


tuned = quadsmc.tune(config, progress=show)
print(f"\n{tuned.verdict}")

paper = quadsmc.simulate("helix")                      # the paper's gains (paper_smc)
mine = quadsmc.simulate("helix", gains=tuned.gains)    # the same scenario, tuned gains
for label, run in (("paper", paper), ("tuned", mine)):
    p = run.metrics["position"]
    print(f"{label}: IAE x {p['x']['iae']:.4f}  y {p['y']['iae']:.4f}  z {p['z']['iae']:.4f} m s")

fig = plt.figure(figsize=(11, 4.5))
ax = fig.add_subplot(1, 2, 1, projection="3d")
ax.plot(*paper.log["p_d"].T, "k:", label="reference")
ax.plot(*paper.log["p_WB"].T, label="paper gains")
ax.plot(*mine.log["p_WB"].T, label="tuned gains")
ax.set_xlabel("x [m]"), ax.set_ylabel("y [m]"), ax.set_zlabel("z [m]")
ax.legend()
ax2 = fig.add_subplot(1, 2, 2)
for label, run in (("paper gains", paper), ("tuned gains", mine)):
    err = (run.log["e_p"] ** 2).sum(axis=1) ** 0.5
    ax2.semilogy(run.log["t"], err, label=label)
ax2.set_xlabel("t [s]"), ax2.set_ylabel("|p_d - p| [m]"), ax2.grid(True, which="both")
ax2.legend()
fig.suptitle("helix: paper vs tuned SMC gains")
fig.tight_layout()
fig.savefig(out_png, dpi=110)
print(f"wrote {out_png}")
