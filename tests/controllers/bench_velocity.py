"""Per-update cost of the speed controller (a timing script, not a test; run by hand):

    .venv/bin/python tests/controllers/bench_velocity.py [BEFORE]

the scalar VelocityController (N = 1, with the estimates read as run.py reads them) and
VelocityControllerBank for N = 1, 16, 1024.  BEFORE: a folder holding an older copy of the
package as old_controllers/ (e.g. git archive 16aebcc controllers | tar -x, renamed), timed
against the current one, interleaved (shared machines are noisy: take the ratios).
"""
import sys
import time
import timeit

import numpy as np

import scotch_yoke_sim.controllers as new

if len(sys.argv) > 1:
    sys.path.insert(0, sys.argv[1])
    import old_controllers as old
else:
    old = None
from scotch_yoke_sim.model import analytic
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.sim.kernel import ESTIMATES

p = Params(); W = p.design_speed

def scalar(c, full):
    ref = c.SmoothStart(W, 2.0) if full else c.ConstantSpeed(W)
    return c.VelocityController(c.make_design(0.1, 0.1), ref, mode="torque-observer",
        inertia=lambda phi: float(analytic.inertia(p, phi)),
        residual=lambda phi, dphi: float(analytic.residual_torque(p, phi, dphi)),
        compensate_residual=full, encoder_counts=4096 if full else None,
        noise_std=1e-4 if full else 0.0, torque_limit=5.0 if full else None, seed=1, dphi0=W)

def per_update(ctrl, phi_of, read=True, n=5000, repeat=7):
    h = ctrl.period; k = [0]
    def step():
        t = k[0] * h
        ctrl.update(t, phi_of(t))
        if read:  # as run.py does after every update
            est = ctrl.estimates; [est[name] for name in ESTIMATES]
        k[0] += 1
    # CPU time of this process: less disturbed by other processes than wall time
    return min(timeit.repeat(step, number=n, repeat=repeat, timer=time.process_time)) / n

for full in (False, True):
    label = "compensate+encoder+noise+limit, SmoothStart" if full else "plain, ConstantSpeed"
    res = {"old": [], "new": []}
    for _ in range(5):  # interleaved, the machine is shared
        for name, c in (("old", old), ("new", new)):
            if c is not None:
                res[name].append(per_update(scalar(c, full), lambda t: W * t))
    nw = min(res["new"])
    if old is None:
        print(f"scalar N=1 {label}: {nw*1e6:.1f} us/update")
    else:
        o = min(res["old"])
        print(f"scalar N=1 {label}: before {o*1e6:.1f} us, after {nw*1e6:.1f} us "
              f"({100*(nw/o-1):+.0f} %)")

def bank(N, mixed):
    rng = np.random.default_rng(0)
    ps = [Params(crank_length=float(rng.uniform(0.08, 0.12)), yoke_mass=float(rng.uniform(4, 6))) for _ in range(N)]
    model = new.YokeModel.from_params(ps)
    kw = dict(mode="torque-observer")
    if mixed:
        kw = dict(mode=[new.MODES[k % 3] for k in range(N)],
                  measurement_hold=["foh", "zoh"] * (N // 2) + ["foh"] * (N % 2),
                  encoder_counts=[None if k % 2 else 4096 for k in range(N)],
                  noise_std=[1e-4 * (k % 2) for k in range(N)], seed=list(range(N)),
                  torque_limit=[None if k % 3 else 5.0 for k in range(N)],
                  compensate_residual=[k % 2 == 0 for k in range(N)])
    Ts = [0.1, 0.2, 0.5, 1.0]
    designs = new.make_designs([Ts[k % 4] for k in range(N)], [Ts[(k // 4) % 4] for k in range(N)])
    return new.VelocityControllerBank(designs, new.SpeedReferences(W, n=N), inertia=model.inertia,
                                      residual=model.residual, dphi0=W, **kw)

for N in (1, 16, 1024):
    for mixed in (False, True):
        ctrl = bank(N, mixed)
        phis = np.zeros(N)
        dt = per_update(ctrl, lambda t: phis + W * t, read=False, n=2000 if N < 1024 else 500, repeat=5)
        print(f"bank N={N:5d} {'mixed settings' if mixed else 'torque-observer'}: {dt*1e6:.1f} us/update "
              f"({dt/N*1e9:.0f} ns per variant)")
