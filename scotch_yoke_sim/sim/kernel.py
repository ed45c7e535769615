"""One physics step of N Scotch yoke simulations: the one definition of a step's physics and control.

A single run (scotch_yoke_sim.sim.loop, N = 1) and a batched sweep (N variants on a BatchSim) both
step through this kernel, vectorised over the leading variant axis; a step (`StepKernel.step`):
  1. the input: the prescribed crank angle phi0 + w t (constant-speed runs: the drive equality's
     target, led by its steady lag), or at each controller tick the controller's torque on the
     angle measured at the step's start (held in between);
  2. the friction levels from each variant's reactions measured in the step before (eq. 20-21):
     the bearing torque -level sgn(phi') applied at O, the slot's and rail's dry-friction levels;
  3. the start-of-step state logged, the step, then the step's outputs logged (MuJoCo reports a
     step's forces after it, for the state at its start), into a RawLog of (N, rows) rows,
     with the friction torque applied at O;
  4. divergence per variant (non-finite or runaway crank speed, MuJoCo's bad acceleration).

`advance` steps a block of steps: one by one through `step`, or natively in one call into
MuJoCo (`Sims.advance`, a persistent Batch's rollout) where the model has the engine plugin
(scotch_yoke_sim.model.plugin): the kernel sets the block's first step's inputs (1, 2 but the
crank's torque), and the plugin applies the crank's friction at every step and sets every later
step's drive target and prismatic levels, with the same IEEE operations as `_inputs` and
`_apply_friction`: the two ways give bit-identical runs. A block holds at most one controller
tick, at its start, so a closed loop steps a controller period a call and a constant-speed run
up to a chunk's end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, Sequence, cast

import numpy as np

from ..model import plugin
from ..model.friction import friction_for, friction_model, signed
from ..model.plant import Plant
from ..model.spec import FRICTION_FIELDS

ESTIMATES = ("phi_ref", "dphi_ref", "phi_hat", "dphi_hat", "d_hat", "D_hat", "u")
"""Controller signals recorded at every update and held between updates (trace columns): those of
the paper's controller; another controller names its own in `estimate_names` (a subset), and
the others stay NaN."""


class Sims(Protocol):
    """What the kernel needs of a back end (scotch_yoke_sim.sim.backends)."""

    n: int
    qpos: np.ndarray
    qvel: np.ndarray
    ctrl: np.ndarray
    qfrc_applied: np.ndarray
    eq_data: np.ndarray
    frictionloss: np.ndarray
    sensordata: np.ndarray
    qacc: np.ndarray

    @property
    def time(self) -> np.ndarray: ...
    def read_state(self, out: np.ndarray) -> None:
        """Copy (time, qpos, qvel) of every simulation into out, (N, 1 + nq + nv)."""
    def step(self) -> None: ...
    def any_bad_acceleration(self) -> bool: ...


class NativeSims(Sims, Protocol):
    """A back end that steps blocks inside MuJoCo (backends.BatchSim, persistent)."""

    numeric_data: np.ndarray

    def advance(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...


def steps_natively(plants: Sequence[Plant]) -> bool:
    """Whether a kernel over these plants can step blocks inside MuJoCo (`StepKernel.advance`): the
    friction model is the engine plugin's and the plugin is in every plant's model (Plant.has_plugin).
    The plugin then applies the crank's bearing friction, sets the slot's and rail's friction
    levels and moves the prescribed drive's target at every step, as `step` does."""
    compiled = all(getattr(friction_model(p.params.friction_model), "native", False) for p in plants)  # the plugin's model
    return compiled and all(p.has_plugin for p in plants)


class BankController(Protocol):
    """A controller of N variants: torques (N,) [N m] for times (N,) [s] and angles (N,) [rad];
    `estimates` maps its `estimate_names` (default ESTIMATES) to (N,) arrays after each update;
    `period` [s]."""

    period: float
    estimates: dict[str, np.ndarray]

    def update(self, t: np.ndarray, phi_measured: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class Drive:
    """How the variants are driven: prescribed speed w [rad/s] (None: by the controller), start
    angle phi0 [rad], friction start [s] (inf: never), divergence limit on |phi'| [rad/s]."""

    speed: np.ndarray | None
    phi0: np.ndarray
    friction_start: np.ndarray
    max_speed: np.ndarray


class StepKernel:
    """Steps `sims` (one per plant, in order) and logs into `raw` rows 1..rows (row 0: the step
    before the chunk). `diverged[k]` and `why[k]` say when variant k stopped; `kept_steps`
    counts their kept steps (a diverged step is not kept).

    One code path for every N: the simulations' arrays are bound once as views indexed by entry
    (entry i is a number for a single simulation, a (N,) column for a batch: `cols` below), so
    the same lines do plain-float math at N = 1 (a numpy operation on one value costs as much as
    ten float ones) and numpy over the variants of a batch."""

    def __init__(self, sims: Sims, plants: Sequence[Plant], drive: Drive, rows: int,
                 controller: BankController | None = None, steps_per_control: int = 1,
                 native: bool = False, ends: np.ndarray | None = None) -> None:
        p0 = plants[0]
        self.sims, self.plant, self.drive, self.controller = sims, p0, drive, controller
        self.plants = list(plants)  # each variant decodes with its own plant (springs, masses, geometry)
        self.n = n = len(plants)
        self._K = K = 0 if n == 1 else slice(None)
        self.dt = dt = float(p0.model.opt.timestep)
        self.steps_per_control = steps_per_control
        par = [p.params for p in plants]
        self._friction = friction_for(par[0] if n == 1 else par)
        self._block_mass = float(par[0].block_mass) if n == 1 else np.array([q.block_mass for q in par])
        self._prismatic = any(q.friction_slot > 0 or q.friction_rail > 0 for q in par)
        lead = np.array([p._drive_lead for p in plants])
        self._speed = None if drive.speed is None else drive.speed[K]
        self._target0 = None if drive.speed is None else (drive.phi0 + lead * drive.speed)[K]
        self._t_on = drive.friction_start - 0.5 * dt
        self._max_speed = float(drive.max_speed[0]) if n == 1 else drive.max_speed
        first_on = float(np.min(self._t_on))  # no variant's friction acts before this step
        self._i_first_on = int(first_on / dt) - 2 if math.isfinite(first_on) else None
        self._any_on = self._all_on = False
        self.raw = r = p0.raw_log(rows + 1, nsim=n)
        self._width = r.state.shape[-1]  # (time, qpos, qvel) of a row; `advance`'s records carry the plugin's state after it
        # per-step access by entry, bound once: entry i of a simulation's array is a number at N = 1
        # and a (N,) column of a batch's (views of the live arrays, so reading them costs no copy)
        cols = (lambda x: x[0]) if n == 1 else (lambda x: x.T if x.ndim == 2 else np.moveaxis(x, 0, -1))  # noqa: E731
        self._qvel, self._qfrc, self._ctrl = cols(sims.qvel), cols(sims.qfrc_applied), cols(sims.ctrl)
        self._eq, self._fl = cols(sims.eq_data), cols(sims.frictionloss)
        self._loads = p0.loads_reader(cols(sims.sensordata), cols(sims.qacc), self._block_mass, self._prismatic)
        self._cols = cols
        self._rows = ([] if native else  # (natively a row is read at a block's start only: made then)
                      [(r.state[:, j], cols(r.state[:, j]), (r.sensordata[:, j], r.qacc[:, j])) for j in range(rows + 1)])
        self._applied = cols(r.applied)
        self.n_est = rows // steps_per_control + 2  # update rows a chunk can span, as a ring
        self.estimate_names = tuple(getattr(controller, "estimate_names", ESTIMATES))
        unknown = set(self.estimate_names) - set(ESTIMATES)
        if unknown:
            raise ValueError(f"controller estimates {sorted(unknown)} are not trace columns: must be among {ESTIMATES}")
        self._not_estimated = [name for name in ESTIMATES if name not in self.estimate_names]
        self.estimates = np.full((n, self.n_est, len(self.estimate_names)), np.nan)
        self.friction_on = np.zeros(n, dtype=bool)
        self.diverged = np.zeros(n, dtype=bool)
        self.why: list[str | None] = [None] * n
        self._stopped = np.zeros(n, dtype=np.int64)
        # each variant's last step + 1 (a batch steps to the longest; the others' later steps are not kept)
        self.ends = np.full(n, np.iinfo(np.int64).max) if ends is None else np.asarray(ends, dtype=np.int64)
        # row 0: the state at t = 0, whose reactions set the first step's friction
        sims.read_state(r.state[:, 0])
        r.sensordata[:, 0], r.qacc[:, 0] = sims.sensordata, sims.qacc
        r.applied[:, 0] = sims.qfrc_applied[:, p0.dof_O]
        self.native = native  # blocks stepped inside MuJoCo, the friction and the drive by the model's plugin
        if native:
            if not self._friction.native:
                raise ValueError("native stepping needs the friction model of the engine plugin (steps_natively)")
            if not all(p.has_plugin for p in plants):  # without it the friction would be missing
                raise RuntimeError(f"native stepping needs models with the friction plugin: {plugin.why_not()}")
            self._arm(cast(NativeSims, sims).numeric_data, lead)

    def _arm(self, numeric: np.ndarray, lead: np.ndarray) -> None:
        """Natively: what the plugin applies, in each simulation's numeric (FRICTION_FIELDS, (N, ...)):
        the friction from t_on (armed where it ever acts) and the drive's moving target."""
        drive, field = self.drive, FRICTION_FIELDS.index
        adr = self.plant.friction_numeric
        self._armed = adr + field("armed")  # the numeric's column saying whether the friction acts
        numeric[:, adr + field("t_on")] = self._t_on
        numeric[:, self._armed] = np.isfinite(self._t_on)
        if drive.speed is not None:
            numeric[:, adr + field("driven")] = 1.0
            numeric[:, adr + field("drive_target0")] = drive.phi0 + lead * drive.speed
            numeric[:, adr + field("drive_speed")] = drive.speed

    # -- per step ---------------------------------------------------------------------------
    def step(self, i: int, j: int) -> None:
        """Physics step i of the run, logged in raw row j (j - 1 holds the step before).

        The friction work is skipped while no variant's friction acts, the prismatic friction
        while none has any, the divergence bookkeeping until a variant diverges (`scan`)."""
        s = self.sims
        state, now, out = self._rows[j]  # now[0]: time [s], now[1 + qpos index]: positions
        s.read_state(state)  # the start-of-step state, logged before the inputs (which it does not hold)
        self._inputs(i, j, state, now, crank=True)
        if self.controller is not None and i % self.steps_per_control == 0:
            self._tick(i, now)
        s.step()
        sensordata, qacc = out
        sensordata[...] = s.sensordata
        qacc[...] = s.qacc

    def _inputs(self, i: int, j: int, state: np.ndarray, now, crank: bool) -> None:
        """Step i's inputs set between steps, from its start-of-step state (logged in row j): the
        prescribed drive's target, and once a variant's friction acts, the slot's and rail's
        friction levels and (`crank`) the crank's bearing friction. (Natively the plugin applies the
        crank's and sets the others for every later step of a block.)"""
        if self._target0 is not None:  # prescribed motion: the drive equality's target, led by its lag
            self._eq[self.plant.eq_drive, 0] = self._target0 + self._speed * now[0]
        if not self._all_on and self._i_first_on is not None and i >= self._i_first_on:
            self.friction_on |= state[:, 0] >= self._t_on
            self._any_on, self._all_on = bool(self.friction_on.any()), bool(self.friction_on.all())
        if self._any_on and (crank or self._prismatic):
            applied = self._apply_friction(crank)
            if crank:
                self._applied[j] = applied

    def block(self, i: int, j: int, rows: int, n_steps: int, most: int) -> int:
        """Steps in the block that starts at run step i in chunk row j: up to the chunk's end
        (row `rows`), the run's end (`n_steps`) and the next controller tick (a block holds at
        most one, at its start), and at most `most` otherwise."""
        k = min(n_steps - i, rows - j + 1, most)
        return k if self.controller is None else min(k, self.steps_per_control - i % self.steps_per_control)

    def advance(self, i: int, j: int, k: int) -> None:
        """Physics steps i..i+k-1 of the run, logged in raw rows j..j+k-1: one by one (`step`),
        or natively in one call into MuJoCo. A block holds at most one controller tick, at its
        first step (k <= steps_per_control - i % steps_per_control)."""
        if not self.native:
            for q in range(k):
                self.step(i + q, j + q)
            return
        state = self.raw.state[:, j]
        now = self._cols(state)
        self.sims.read_state(state)
        self._inputs(i, j, state, now, crank=False)  # the block's first step's (a call does not keep the plugin's)
        if self.controller is not None and i % self.steps_per_control == 0:
            self._tick(i, now)
        after, sensordata, qacc = cast(NativeSims, self.sims).advance(k)
        r, width = self.raw, self._width
        r.state[:, j + 1:j + k] = after[:, :k - 1, :width]  # the last one: the next block's start, read then
        r.applied[:, j:j + k] = after[:, :, width + self.plant.plugin_state_adr]  # the torque the plugin applied at O
        r.sensordata[:, j:j + k] = sensordata
        r.qacc[:, j:j + k] = qacc

    def _tick(self, i: int, now) -> None:
        """The controller's update at step i, on the angle at the step's start (`now`); its
        torque is held until the next tick."""
        controller = cast(BankController, self.controller)  # a tick: there is one
        self._ctrl[0] = controller.update(now[0], now[1 + self.plant.qpos_O])
        est = controller.estimates
        row = [est[k] for k in self.estimate_names]
        self.estimates[:, (i // self.steps_per_control) % self.n_est] = row if self.n == 1 else np.stack(row, -1)

    def _apply_friction(self, crank: bool = True):
        """Eq. 20-21 from the loads of the step before (still the simulations' outputs, as logged
        in the row before): with `crank` the bearing torque at O for the step, returned, and the
        prismatic joints' dry-friction levels. The levels are not logged: `decode` computes them
        again from the logged rows with the same functions (Plant.loads, Friction.levels)."""
        p, loads = self.plant, self._loads()
        on = 1.0 if self._all_on else self.friction_on
        applied = None
        if crank:
            applied = signed(self._friction.crank_level(loads[0], loads[1]) * on, self._qvel[p.dof_O])  # O and A, at O
            self._qfrc[p.dof_O] = applied
        if self._prismatic:
            lv = self._friction.levels(*loads)
            self._fl[p.dof_slot], self._fl[p.dof_rail] = lv.slot * on, lv.rail * on
        return applied

    def scan(self, i0: int, j0: int, j1: int) -> None:
        """Divergence in the steps logged in rows j0..j1 (run steps i0 ..), checked after them:
        a step diverged when the crank speed after it is not finite or above the limit, or when
        MuJoCo reported a bad acceleration in it (and reset the state: the time after the step
        is then not later than before it). Checked every few steps rather than every step (a
        step's check costs more than its physics at N = 1); a diverged step and the steps after
        it are not kept (`kept_steps`)."""
        if j1 < j0:
            return
        s, p, raw = self.sims, self.plant, self.raw
        if self.n == 1 and not self.diverged[0]:  # one simulation: first the cheap test that nothing went wrong
            t_now, v_now = s.time[0], self._qvel[p.dof_O]
            if abs(v_now) <= self._max_speed and t_now > raw.time[0, j1] and not s.any_bad_acceleration():
                return  # a runaway speed stays out of range (NaN included), a reset leaves the time behind
        v_after = np.concatenate([raw.qvel[:, j0 + 1:j1 + 1, p.dof_O], s.qvel[:, None, p.dof_O]], axis=1)
        t_after = np.concatenate([raw.time[:, j0 + 1:j1 + 1], s.time[:, None]], axis=1)
        bad = ~(np.abs(v_after) <= self.drive.max_speed[:, None]) | (t_after <= raw.time[:, j0:j1 + 1])
        bad &= ~self.diverged[:, None]
        bad &= (i0 + np.arange(j1 - j0 + 1))[None, :] < self.ends[:, None]  # after its end a variant is done
        if not bad.any():
            return
        for k in np.flatnonzero(bad.any(axis=1)):
            r = int(np.argmax(bad[k]))
            reset = t_after[k, r] <= raw.time[k, j0 + r]
            self.why[k] = (f"at t = {raw.time[k, j0 + r]:.4f} s the crank speed is {v_after[k, r]:.4g} rad/s"
                           f"{' (MuJoCo reported a bad acceleration and reset the state)' if reset else ''}")
            self._stopped[k] = i0 + r  # steps kept: 0 .. i0 + r - 1
            self.diverged[k] = True

    def park(self, which: np.ndarray) -> None:
        """Diverged simulations (mask (N,)) come to rest: no speed, no torque, no friction; they
        step on, unused."""
        s = self.sims
        s.qvel[which] = 0.0
        s.ctrl[which] = 0.0
        s.qfrc_applied[which] = 0.0
        if self.native:
            cast(NativeSims, s).numeric_data[which, self._armed] = 0.0

    def kept_steps(self, done: int) -> np.ndarray:
        """Steps each variant kept after `done` steps of the batch (a diverged step is not kept,
        nor a step after the variant's end)."""
        return np.minimum(np.where(self.diverged, self._stopped, done), self.ends)

    # -- per chunk --------------------------------------------------------------------------
    def decode(self, k: int, buffers: dict[str, np.ndarray], rows: int, base: int) -> None:
        """Variant k's raw rows 1..rows (run steps base..base+rows-1) into trace columns; the
        friction levels of each row from the loads of the row before, as the step had them."""
        plant = self.plants[k]
        raw = self.raw.variant(k)
        plant.decode(raw, buffers, 1, rows + 1)
        sl, before = slice(1, rows + 1), slice(0, rows)
        lv = friction_for(plant.params).levels(*plant.loads(raw.sensordata[before], raw.qacc[before]))
        on = raw.time[sl] >= self._t_on[k]
        v = raw.qvel[sl]
        buffers["fric_O"][sl] = signed(lv.O * on, v[:, plant.dof_O])
        buffers["fric_A"][sl] = signed(lv.A * on, v[:, plant.dof_O])
        buffers["fric_slot"][sl] = signed(lv.slot * on, v[:, plant.dof_slot])
        buffers["fric_rail"][sl] = signed(lv.rail * on, v[:, plant.dof_rail])
        if self.controller is not None:
            ring = (np.arange(base, base + rows) // self.steps_per_control) % self.n_est
            for c, name in enumerate(self.estimate_names):
                buffers[name][1:rows + 1] = self.estimates[k, ring, c]
            for name in self._not_estimated:
                buffers[name][1:rows + 1] = np.nan

    def end_chunk(self, rows: int) -> None:
        """The chunk's last step becomes row 0 of the next; the chunk's friction is cleared."""
        self.raw.copy_row(rows, 0)
        self.raw.applied[:, 1:] = 0.0


__all__ = ["ESTIMATES", "Drive", "StepKernel", "steps_natively"]
