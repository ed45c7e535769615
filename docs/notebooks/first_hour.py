# %% [markdown]
# # A first hour with scotch-yoke-sim
#
# A percent-format notebook: open it in Jupyter or VS Code as cells (`jupytext --to ipynb
# first_hour.py` makes an .ipynb), or run it whole with `python first_hour.py`. It writes
# nothing: every run here stays in memory (`out=None`), so it runs from any folder.
# `tests/test_docs.py` runs it and checks what it prints against closed forms.

# %%
import numpy as np

import scotch_yoke_sim as sy

# %% [markdown]
# ## The paper's mechanism and its closed forms
# `Params()` is the paper's example (eq. 23). Eq. 14 gives the spring stiffness that cancels
# the yoke's inertial torque at the design speed; with it the joint reactions are constant.

# %%
p = sy.Params()
k = sy.analytic.spring_stiffness(p)  # eq. 14: k = m3 w^2 [N/m]
F01, F21 = sy.analytic.balanced_reactions(p)  # |F01|, |F21| balanced [N]
print(f"design speed {p.design_speed:.4f} rad/s, k = {k:.1f} N/m")
print(f"closed form, balanced: |F01| = {F01:.3f} N, |F21| = {F21:.3f} N")

# %% [markdown]
# ## The constant-speed study, simulated
# The four cases of `paper_constant_speed` (unbalanced or balanced, with or without bearing
# friction), two revolutions each, the second analysed. Every figure is in `result.figures`,
# named `<case>.<figure>`.

# %%
result = sy.run_scenario("paper_constant_speed")  # in memory: nothing written
print("verdicts:", result.verdicts)
balanced = result.figures
print(f"simulated, balanced: |F01| from {balanced['balanced.F01_min_sim']:.4f} "
      f"to {balanced['balanced.F01_max_sim']:.4f} N")
print(f"input torque amplitude: unbalanced {balanced['unbalanced.torque_amplitude_sim']:.4f} N m, "
      f"balanced {balanced['balanced.torque_amplitude_sim']:.2e} N m")
print(f"bearing friction torque, balanced: {balanced['balanced_friction.friction_mean_sim']:.4f} N m")

# %% [markdown]
# ## The signals themselves
# `signals()` gives the analysed revolution at the full rate: time [s], crank angle [rad],
# input torque [N m], reactions (n, 3) [N], ...

# %%
unbalanced = next(r for r in result.runs if r.name == "unbalanced").signals()
phi, tau = unbalanced["phi"], unbalanced["tau"]
closed_form = sy.analytic.inertial_input_torque(p, phi)  # eq. 6 [N m]
print(f"{len(phi)} samples; largest |tau - eq. 6| = {np.max(np.abs(tau - closed_form)):.2e} N m")

# %% [markdown]
# ## Change one value
# A heavier yoke (6 kg) with the paper's springs left as they were: the springs no longer
# cancel the yoke's inertia, and a residual input torque 0.5 l^2 |k - m3 w^2| appears.

# %%
heavier = sy.with_values("paper_constant_speed", {
    "params.yoke_mass": 6.0, "params.spring_stiffness": k, "run.cases": ["balanced"]})
figures = sy.run_scenario(heavier).runs[0].figures
residual = 0.5 * p.crank_length**2 * abs(k - 6.0 * p.design_speed**2)
print(f"6 kg yoke, paper's springs: torque amplitude {figures['torque_amplitude_sim']:.4f} N m "
      f"(closed form {residual:.4f} N m)")

# %% [markdown]
# ## A small sweep, batched
# Five yoke masses in one batched run (MuJoCo's `mujoco.batch`): one table, a row per variant.

# %%
sweep = sy.with_values(heavier, {"sweep": {"field": "params.yoke_mass", "values": [4.0, 4.5, 5.0, 5.5, 6.0]}})
table = sy.run_sweep(sweep, threads=1).table
for row in table.select(["variant", "verdict", "balanced.torque_amplitude_sim"]).to_pylist():
    print(f"{row['variant']:>14}  {row['verdict']}  {row['balanced.torque_amplitude_sim']:.4g} N m")
