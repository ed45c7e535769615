"""sim.backends: the batched back end's block stepping (BatchSim.advance) gives the same records
through MuJoCo's public Batch.rollout and through its guarded fast path; the guard refuses a
binding of another shape, loudly."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.model.plant import FRICTION_FIELDS, Plant
from scotch_yoke_sim.sim import backends
from scotch_yoke_sim.sim.backends import BatchSim


def _armed_batch(fast: bool) -> BatchSim:
    plants = [Plant(Params()), Plant(Params(friction_O=0.3, yoke_mass=6.0))]
    for p in plants:
        p.start(0.0, 10 * math.pi, None)
    sims = BatchSim(plants, nthread=2, persistent=True)
    adr = plants[0].friction_numeric
    sims.numeric_data[:, adr + FRICTION_FIELDS.index("t_on")] = 0.0
    sims.numeric_data[:, adr + FRICTION_FIELDS.index("armed")] = 1.0
    if not fast:
        sims._fast = None
    return sims


def test_the_fast_path_and_the_public_rollout_record_the_same_bits():
    fast, public = _armed_batch(True), _armed_batch(False)
    assert fast._fast is not None  # this MuJoCo's binding has the known shape
    for k in range(20):  # the first call of each size takes the public path in both
        fast.ctrl[:] = public.ctrl[:] = 0.5 + 0.01 * k
        got, want = fast.advance(10), public.advance(10)
        for a, b in zip(got, want):
            np.testing.assert_array_equal(a, b)
    assert (got[0][:, :, -1] < 0).all()  # the plugin's torque, recorded after the state: it acted


def test_a_binding_of_another_shape_takes_the_public_call_and_says_so(monkeypatch):
    class Other:
        def rollout(self, *args):  # no pybind signature line: not the binding the fast path knows
            return 0

    batch = _armed_batch(True).batch
    monkeypatch.setattr(batch, "_b", Other())
    monkeypatch.setattr(backends, "_warned", [])
    with pytest.warns(RuntimeWarning, match="binding is not the one scotch_yoke_sim knows"):
        assert backends._fast_rollout(batch) is None
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert backends._fast_rollout(batch) is None  # said once
