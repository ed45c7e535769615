"""The step kernel on both back ends: a batch of N variants steps exactly as N single runs."""

import math

import numpy as np
import pytest

from scotch_yoke_sim.sim.backends import BatchSim, SingleSim
from scotch_yoke_sim.sim.kernel import Drive, StepKernel
from scotch_yoke_sim.model.params import Params
from scotch_yoke_sim.model.plant import Plant
from scotch_yoke_sim.model.trace import Trace

ROWS = 500


def constant_speed_plants(variants):
    plants = []
    for p in variants:
        plant = Plant(p)
        plant.start(0.0, p.design_speed, p.design_speed)
        plants.append(plant)
    return plants


def drive(variants, friction_start):
    a = lambda f: np.array([f(p) for p in variants], dtype=float)  # noqa: E731
    return Drive(speed=a(lambda p: p.design_speed), phi0=a(lambda p: 0.0),
                 friction_start=a(lambda p: friction_start), max_speed=a(lambda p: 1e3))


def stepped(sims, plants, variants, steps=ROWS, friction_start=0.01):
    k = StepKernel(sims, plants, drive(variants, friction_start), ROWS)
    for i in range(steps):
        k.step(i, i + 1)
    k.scan(0, 1, steps)
    out = []
    for v in range(len(plants)):
        tr = Trace(ROWS + 1)
        k.decode(v, tr.buffers, steps, 0)
        tr.n = steps + 1
        out.append({name: arr[1:] for name, arr in tr.columns().items()})
    return out, k


@pytest.mark.parametrize("nthread, friction_start", [(1, 0.01), (2, 0.01), (2, 0.0)])
def test_a_batch_of_variants_steps_bit_for_bit_as_single_runs(nthread, friction_start):
    """From t = 0 the first step's friction comes from the initial state's reactions: the
    batch must hold them before its first step as the single MjData does."""
    variants = [Params(), Params(yoke_mass=6.0, springs=False), Params(crank_length=0.12, friction_slot=0.1),
                Params(design_speed=25.0, block_mass=0.8)]
    single = [stepped(SingleSim(p), [p], [v], friction_start=friction_start)[0][0]
              for p, v in zip(constant_speed_plants(variants), variants)]
    batch, k = stepped(BatchSim(constant_speed_plants(variants), nthread=nthread), constant_speed_plants(variants),
                       variants, friction_start=friction_start)
    assert not k.diverged.any()
    for s, b in zip(single, batch):
        for name in s:
            np.testing.assert_array_equal(s[name], b[name], err_msg=name)
    assert batch[0]["fric_O"][-1] < 0 and batch[2]["fric_slot"].any()  # friction acted, prismatic too


def test_a_diverging_variant_stops_and_the_others_go_on():
    variants = [Params(), Params()]
    plants = constant_speed_plants(variants)
    sims = BatchSim(plants, nthread=1)
    d = drive(variants, math.inf)
    d = Drive(d.speed, d.phi0, d.friction_start, np.array([1e3, 10.0]))  # variant 1: a limit it exceeds
    k = StepKernel(sims, plants, d, ROWS)
    for i in range(50):
        k.step(i, i + 1)
    k.scan(0, 1, 50)
    assert list(k.diverged) == [False, True] and "crank speed" in k.why[1]
    assert list(k.kept_steps(50)) == [50, 0]


def test_one_steps_loads_in_floats_equal_the_batched_arrays_bit_for_bit():
    """Plant.loads on one simulation's row (floats, the single run's per-step path) and on a
    chunk of rows (numpy, a batch's path and decode's) are the same lines and the same IEEE
    operations: not one ulp apart."""
    p = Params(friction_slot=0.1, friction_rail=0.2)
    plant = constant_speed_plants([p])[0]
    _, k = stepped(SingleSim(plant), [plant], [p], steps=50)
    raw = k.raw.variant(0)
    rows = plant.loads(raw.sensordata[1:51], raw.qacc[1:51])
    for j in (1, 25, 50):
        one = plant.loads(raw.sensordata[j], raw.qacc[j])
        assert all(isinstance(v, float) for v in one)
        assert list(one) == [float(r[j - 1]) for r in rows]


def closed_loop_kernel(plants, variants, native, friction_start=0.0123, steps=ROWS):
    """Closed loops of `variants` on one back end: a bank of their controllers (the sweep's),
    natively on a persistent batch or step by step (one MjData for a single variant)."""
    from scotch_yoke_sim.runner.closed_loop import build_controllers
    from scotch_yoke_sim.config.scenario import ControllerSettings, LoopSettings
    from scotch_yoke_sim.runner.bank import GuardedBank

    loop = LoopSettings(duration=steps * 1e-4, friction_start=friction_start)
    n = len(variants)
    bank = build_controllers(variants, [ControllerSettings()] * n, [loop] * n, floats=n == 1 and not native)
    controller = bank if n == 1 and not native else GuardedBank(bank)
    sims = BatchSim(plants, nthread=2, persistent=True) if native else (SingleSim(plants[0]) if n == 1 else BatchSim(plants))
    a = lambda v: np.full(n, v, dtype=float)  # noqa: E731
    k = StepKernel(sims, plants, Drive(None, a(0.0), a(friction_start), a(1e3)), steps, controller, 10, native)
    i = 0
    while i < steps:
        size = k.block(i, i + 1, steps, steps, steps)
        k.advance(i, i + 1, size)
        i += size
    k.scan(0, 1, steps)
    out = []
    for v in range(n):
        tr = Trace(steps + 1)
        k.decode(v, tr.buffers, steps, 0)
        tr.n = steps + 1
        out.append({name: arr[1:] for name, arr in tr.columns().items()})
    return out, k


def closed_loop_plants(variants):
    plants = []
    for p in variants:
        plant = Plant(p)
        plant.start(0.0, p.design_speed, None)
        plants.append(plant)
    return plants


def test_closed_loops_in_a_native_batch_step_as_single_runs_step_by_step():
    """The back ends and the two ways of stepping, together: a batch of closed loops stepped
    inside MuJoCo (friction by the model's plugin, a bank of controllers) equals each variant
    run alone on one MjData with the friction and the controller in Python, bit for bit."""
    variants = [Params(), Params(yoke_mass=5.5, friction_O=0.3), Params(springs=False), Params(design_speed=25.0)]
    batch, k = closed_loop_kernel(closed_loop_plants(variants), variants, native=True)
    assert k.native and not k.diverged.any()
    for v, p in enumerate(variants):
        (single,), ks = closed_loop_kernel(closed_loop_plants([p]), [p], native=False)
        assert not ks.native
        for name in single:
            np.testing.assert_array_equal(batch[v][name], single[name], err_msg=f"variant {v}: {name}")
        assert (single["fric_total"][single["t"] >= 0.0123] < 0).all()


def test_constant_speed_variants_in_a_native_batch_step_as_single_runs_step_by_step():
    """Constant-speed variants, some with slot and rail friction, stepped inside MuJoCo in blocks
    of every size (the plugin moves each drive's target and sets each prismatic level per step)
    equal each variant stepped alone in Python, bit for bit."""
    variants = [Params(), Params(crank_length=0.12, friction_slot=0.1), Params(springs=False, friction_rail=0.2),
                Params(design_speed=25.0, block_mass=0.8)]
    plants = constant_speed_plants(variants)
    sims = BatchSim(plants, nthread=2, persistent=True)
    k = StepKernel(sims, plants, drive(variants, 0.0123), ROWS, native=True)
    i = 0
    for size in (1, 7, 64, 200, ROWS):  # blocks of several sizes, to the chunk's end
        size = min(size, ROWS - i)
        k.advance(i, i + 1, size)
        i += size
    k.scan(0, 1, ROWS)
    assert not k.diverged.any()
    for v, p in enumerate(variants):
        single = stepped(SingleSim(constant_speed_plants([p])[0]), constant_speed_plants([p]), [p],
                         friction_start=0.0123)[0][0]
        tr = Trace(ROWS + 1)
        k.decode(v, tr.buffers, ROWS, 0)
        tr.n = ROWS + 1
        for name, arr in tr.columns().items():
            np.testing.assert_array_equal(arr[1:], single[name], err_msg=f"variant {v}: {name}")
