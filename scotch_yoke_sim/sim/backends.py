"""Two ways to step N simulations of the Scotch yoke, behind one small interface.

The step kernel (scotch_yoke_sim.sim.kernel) reads and writes (N, ...) arrays and calls `step()`:
- `SingleSim`: one plant's MjData and MjModel (N = 1); the arrays are views of theirs;
- `BatchSim`: N plants stepped by mujoco.batch.Batch on a thread pool. The plants must share
  the model's layout (compiled from the one MJCF, with their own parameters); every model field
  in which they differ becomes a per-simulation field (`Batch.expand`), copied from each plant's
  compiled model, so simulation k runs exactly plant k's model (bit-identical to stepping it
  alone; plants made on a template, Plant(template=...), bring their own values of the fields
  their parameters change, and the fields derived from those are computed per simulation by
  mj_setConst, as compiling does). The per-step inputs (drive target in eq_data, the slot's and rail's dry-friction
  levels) are per-simulation fields too; the crank's bearing friction and the motor are state.

Arrays: inputs `eq_data` (N, neq, mjNEQDATA), `frictionloss` (N, nv), `qfrc_applied` (N, nv),
`ctrl` (N, nu); state `qpos` (N, nq), `qvel` (N, nv), `time` (N,); outputs after a step, for
the state at its start (as mj_step), `sensordata`, `qacc`.

A BatchSim made `persistent` keeps one MjData per simulation (the outputs of a simulation's
last step are still there when its next call starts), which the engine plugin needs
(scotch_yoke_sim.model.plugin reads the step before's reactions from them); `advance` then steps
n substeps in one call and records every step's rows. (A call runs each simulation on a model
that holds its per-simulation fields, which the plugin's writes of the next step's inputs change
for the call's later substeps, not in the fields: the kernel sets the first substep's inputs of
every call itself.) (Batch.rollout; its repeated calls skip the
public call's argument checks where MuJoCo's binding has the shape `_fast_rollout` checks).
"""

from __future__ import annotations

import warnings
from typing import Sequence

import mujoco
import mujoco.batch
import numpy as np

from ..model.plant import Plant

_BADQACC = mujoco.mjtWarning.mjWARN_BADQACC
_STATE = int(mujoco.mjtState.mjSTATE_TIME | mujoco.mjtState.mjSTATE_QPOS | mujoco.mjtState.mjSTATE_QVEL)
_INPUT_FIELDS = ("eq_data", "dof_frictionloss", "numeric_data")  # written by the kernel, so always per simulation
_RECORD = (_STATE | int(mujoco.mjtState.mjSTATE_PLUGIN), "sensordata", "qacc")  # `advance`'s records


class SingleSim:
    """One plant (N = 1): (1, ...) views of its MjData and MjModel arrays."""

    def __init__(self, plant: Plant) -> None:
        m, d = plant.model, plant.data
        self._m, self._d = m, d
        self.n = 1
        self.qpos, self.qvel, self.ctrl, self.qfrc_applied = d.qpos[None], d.qvel[None], d.ctrl[None], d.qfrc_applied[None]
        self.sensordata, self.qacc = d.sensordata[None], d.qacc[None]
        self.eq_data, self.frictionloss = m.eq_data[None], m.dof_frictionloss[None]
        self._time = np.zeros(1)
        self._bad_qacc = d.warning[_BADQACC]  # a live view: indexing d.warning costs 6 us a call

    @property
    def time(self) -> np.ndarray:
        """Simulation time [s], (1,)."""
        self._time[0] = self._d.time
        return self._time

    def read_state(self, out: np.ndarray) -> None:
        """(time, qpos, qvel) into out (1, 1 + nq + nv), in one call."""
        mujoco.mj_getState(self._m, self._d, out[0], _STATE)

    def step(self) -> None:
        mujoco.mj_step(self._m, self._d)

    def any_bad_acceleration(self) -> bool:
        return self._bad_qacc.number > 0


class BatchSim:
    """N plants on a mujoco.batch.Batch with `nthread` threads (0: all CPUs); `persistent`: one
    MjData per simulation (for `advance` with the friction plugin)."""

    def __init__(self, plants: Sequence[Plant], nthread: int = 0, persistent: bool = False) -> None:
        base = plants[0].model
        self.n = len(plants)
        self.persistent = persistent
        self.batch = b = mujoco.batch.Batch(base, nsim=self.n, nthread=nthread, persistent=persistent)
        for name in _varying_fields(plants):
            per_sim = b.expand(name)
            for k, p in enumerate(plants):
                per_sim[k] = p.field(name)
        if any(p.fields for p in plants):  # plants made on a template: the fields derived from theirs
            b.set_const()
        self.eq_data, self.frictionloss = b.expand("eq_data"), b.expand("dof_frictionloss")
        self.numeric_data = b.expand("numeric_data")
        self.qpos, self.qvel, self.time = b.bind("qpos"), b.bind("qvel"), b.bind("time")
        self.ctrl, self.qfrc_applied, eq_active = b.bind("ctrl"), b.bind("qfrc_applied"), b.bind("eq_active")
        for k, p in enumerate(plants):  # each plant's own initial state (Plant.start, or as Plant.set_state left it)
            s0 = p.initial or p.state_inputs()
            self.qpos[k], self.qvel[k], self.time[k] = s0["qpos"], s0["qvel"], s0["time"]
            self.ctrl[k], self.qfrc_applied[k], eq_active[k] = s0["ctrl"], s0["qfrc_applied"], s0["eq_active"]
            self.eq_data[k], self.frictionloss[k] = s0["eq_data"], s0["dof_frictionloss"]
            self.numeric_data[k] = p.field("numeric_data")
        # outputs are copied out after every call to the batch: bound before the first one, so that
        # they hold the initial state's reactions (which set the first step's friction)
        self.sensordata, self.qacc = b.bind("sensordata"), b.bind("qacc")
        b.forward()
        w = b.warning  # a live view: (N, mjNWARNING, 2), lastinfo and number
        self._bad_qacc = w[:, _BADQACC, 1] if w.ndim == 3 else w[:, _BADQACC]
        self._records: dict[int, tuple[dict, tuple, list]] = {}  # advance's record buffers and the binding's records, by nstep
        self._fast = _fast_rollout(b)  # Batch.rollout without its checks, where its binding has the known shape

    def read_state(self, out: np.ndarray) -> None:
        """(time, qpos, qvel) of every simulation into out (N, 1 + nq + nv)."""
        nq = self.qpos.shape[1]
        out[:, 0], out[:, 1:1 + nq], out[:, 1 + nq:] = self.time, self.qpos, self.qvel

    def step(self) -> None:
        self.batch.step()

    def advance(self, nstep: int) -> tuple[np.ndarray, ...]:
        """Step every simulation nstep substeps in one call (a persistent batch, the inputs held
        or set by the friction plugin); returns each substep's records, (N, nstep, ...): the state
        after it with the plugin's state (time, qpos, qvel, the torque it applied at O), its
        sensordata and qacc (for the state at its start, as `step`). A simulation that MuJoCo reset
        (bad acceleration) stops, and its remaining records repeat its last ones."""
        if not self.persistent:
            raise RuntimeError("BatchSim.advance needs a persistent batch (the plugin reads the step before)")
        known = self._records.get(nstep)
        if known is None or self._fast is None:  # the public call: it checks the arguments, makes the buffers
            out = self.batch.rollout(nstep, record=_RECORD, out=None if known is None else known[0])
            bufs = tuple(out[item] for item in _RECORD)
            self._records[nstep] = (out, bufs, [(None, item, buf) if isinstance(item, int) else (item, 0, buf)
                                                for item, buf in zip(_RECORD, bufs)])
            return bufs
        # Later calls with the same buffers: what the public call does after its checks of the same
        # arguments, which cost about 25 us a call, a quarter of the paper's closed loop (docs/model.md,
        # "Inside MuJoCo's step"). Guarded by _fast_rollout: another binding takes the public path.
        _, bufs, records = known
        rollout, check = self._fast
        failed = rollout(None, nstep, None, 0, records)
        if failed:
            check(None, failed)  # raises SimulationError naming the simulations
        return bufs

    def any_bad_acceleration(self) -> bool:
        """MuJoCo reported a bad acceleration (and reset the state) in any simulation."""
        return self._bad_qacc[0] > 0 if self.n == 1 else bool(self._bad_qacc.any())  # (.any() costs 2.6 us)


_FAST_SIGNATURE = ("rollout(self: mujoco._batch.Batch, ids: ", "nstep: ", "control: ", "control_spec: ", "records: ")


def _fast_rollout(batch: mujoco.batch.Batch) -> tuple | None:
    """(rollout, check): the binding mujoco.batch.Batch.rollout calls after checking its arguments
    and the check of its result (MuJoCo 4.0 and 4.1: `_b.rollout`, `_check`), used for the repeated
    calls of one run with the same buffers; None, said once as a RuntimeWarning, when their
    shape is not the one this code was written for (then every call takes the public one)."""
    binding, check = getattr(batch, "_b", None), getattr(batch, "_check", None)
    doc = (getattr(getattr(binding, "rollout", None), "__doc__", None) or "").split("\n")[0]
    if callable(check) and all(part in doc for part in _FAST_SIGNATURE) and doc.index("records") > doc.index("nstep"):
        return binding.rollout, check  # type: ignore[union-attr]
    if not _warned:
        _warned.append(True)
        warnings.warn(f"mujoco {mujoco.__version__}: Batch.rollout's binding is not the one scotch_yoke_sim knows; "
                      "every block takes the public Batch.rollout (correct, slower: about 25 us more a call)",
                      RuntimeWarning, stacklevel=2)
    return None


_warned: list[bool] = []


def _varying_fields(plants: Sequence[Plant]) -> list[str]:
    """Model fields in which the plants differ (and the per-step inputs), to expand: those in
    which their distinct compiled models differ, and those that plants made on a template hold."""
    models = list({id(p.model): p.model for p in plants}.values())  # a template's plants share its model
    base = models[0]
    out = list(_INPUT_FIELDS)
    out += sorted({name for p in plants for name in p.fields} - set(out))
    for name in mujoco.batch.MODEL_FIELDS:
        if name in out or name.startswith("opt."):
            continue
        ref = getattr(base, name, None)
        if not isinstance(ref, np.ndarray):
            continue
        ref_bytes = ref.tobytes()  # equal bytes: bit-identical values (a few us a field, not np.array_equal's 14)
        if any(getattr(m, name).tobytes() != ref_bytes for m in models[1:]):
            out.append(name)
    for name in ("timestep", "gravity"):
        if any(not np.array_equal(getattr(m.opt, name), getattr(base.opt, name)) for m in models[1:]):
            raise ValueError(f"the plants of one batch must share opt.{name}")
    return out
