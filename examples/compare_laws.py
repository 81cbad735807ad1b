# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Two laws on two plants, from Python
#
# The standard law (12) and the continuous sliding-mode approximation (16) of Dyrhaug et al.
# (2023) on the paper's AIAUV and on the UVMS (a BlueROV2 Heavy with a Reach Alpha 5 arm),
# each in its short scenario. `vmsctl.sweep` takes the command line's override strings
# (`python -m benchmarks.run -m controller=standard,csma ...`) and returns a DataFrame of
# metrics; `vmsctl.run` returns one run with its time series (docs/python-api.md).
#
# This file is a jupytext script paired with `compare_laws.ipynb`; edit either and run
# `jupytext --sync examples/compare_laws.py`. The tests run it with `VMSCTL_EXAMPLE_SHORT=1`
# (0.5 s runs).

# %%
import os

import matplotlib.pyplot as plt

import vmsctl

LAWS = ["standard", "csma"]
SCENARIO = {"aiauv": "short", "uvms": "uvms_short"}  # 7 s and 4 s, steady state after 5 s, 3 s
SHORT = ["scenario.duration=0.5", "scenario.transient=0.2"] if os.environ.get(
    "VMSCTL_EXAMPLE_SHORT") else []

# %% [markdown]
# ## The metrics of Table 2, one row per run

# %%
runs = {(law, plant): vmsctl.run(f"controller={law}", f"plant={plant}",
                                 f"scenario={scenario}", *SHORT)
        for plant, scenario in SCENARIO.items() for law in LAWS}
table = vmsctl.sweep([f"controller={','.join(LAWS)}", "plant=aiauv", "scenario=short", *SHORT])
table[["controller", "status", "pos_mean_cm", "ori_mean", "energy_thrusters"]]  # swept: controller

# %% [markdown]
# `vmsctl.sweep` and `vmsctl.run` run the same experiment: the AIAUV rows agree.

# %%
for row in table.itertuples():
    assert row.pos_mean_cm == runs[(row.controller, "aiauv")].metrics["pos_mean_cm"]
summary = {key: r.metrics["pos_mean_cm"] for key, r in runs.items()}
summary  # noqa: B018 - the cell's displayed value

# %% [markdown]
# ## End-effector position error over time

# %%
fig, axes = plt.subplots(1, 2, figsize=(10, 3.5), constrained_layout=True)
for ax, plant in zip(axes, SCENARIO, strict=True):
    for law in LAWS:
        ts = runs[(law, plant)].timeseries
        ax.semilogy(ts["t"], 100 * ts["ee_pos_err"].clip(lower=1e-9), label=law)
    ax.set(title=plant, xlabel="t [s]", ylabel="|e_p| [cm]")
    ax.legend()
plt.show()

# %% [markdown]
# ## Steady-state error and thruster energy

# %%
fig, axes = plt.subplots(1, 2, figsize=(10, 3.5), constrained_layout=True)
labels = [f"{law}\n{plant}" for (law, plant) in runs]
axes[0].bar(labels, [r.metrics["pos_mean_cm"] for r in runs.values()])
axes[0].set(ylabel="steady-state mean |e_p| [cm]", yscale="log")
axes[1].bar(labels, [r.metrics["energy_thrusters"] for r in runs.values()])
axes[1].set(ylabel="thruster energy")
plt.show()
for (law, plant), r in runs.items():
    for w in r.warnings:
        print(f"[{law} on {plant}] {w}")
