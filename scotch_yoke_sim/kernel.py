"""One physics step of N Scotch yoke simulations: the one definition of a step's physics and control.

A single run (scotch_yoke_sim.run, N = 1 on a SingleSim) and a batched sweep (N variants on a
BatchSim) both step through `StepKernel.step`, vectorised over the leading variant axis:
  1. the input: the prescribed crank angle phi0 + w t (constant-speed runs: the drive equality's
     target, led by its steady lag), or at each controller tick the controller's torque on the
     angle measured at the step's start (held in between);
  2. the friction levels from each variant's reactions measured in the step before (eq. 20-21):
     the bearing torque -level sgn(phi') applied at O, the slot's and rail's dry-friction levels;
  3. the start-of-step state logged, the step, then the step's outputs logged (MuJoCo reports a
     step's forces after it, for the state at its start), into a RawLog of (N, rows) rows;
  4. divergence per variant (non-finite or runaway crank speed, MuJoCo's bad acceleration).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, Sequence

import numpy as np

from .friction import Friction, signed
from .plant import Plant

ESTIMATES = ("phi_ref", "dphi_ref", "phi_hat", "dphi_hat", "d_hat", "D_hat", "u")
"""Controller signals recorded at every update and held between updates."""


class Sims(Protocol):
    """What the kernel needs of a back end (scotch_yoke_sim.backends)."""

    n: int
    qpos: np.ndarray
    qvel: np.ndarray
    ctrl: np.ndarray
    qfrc_applied: np.ndarray
    eq_data: np.ndarray
    frictionloss: np.ndarray
    sensordata: np.ndarray
    qacc: np.ndarray
    ten_length: np.ndarray

    @property
    def time(self) -> np.ndarray: ...
    def step(self) -> None: ...
    def bad_acceleration(self) -> np.ndarray: ...
    def any_bad_acceleration(self) -> bool: ...


class BankController(Protocol):
    """A controller of N variants: torques (N,) [N m] for times (N,) [s] and angles (N,) [rad];
    `estimates` maps ESTIMATES to (N,) arrays after each update; `period` [s]."""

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
    before the chunk). `diverged[k]` and `why[k]` say when variant k stopped; `steps[k]` counts
    its kept steps (a diverged step is not kept)."""

    def __init__(self, sims: Sims, plants: Sequence[Plant], drive: Drive, rows: int,
                 controller: BankController | None = None, steps_per_control: int = 1) -> None:
        p0 = plants[0]
        self.sims, self.plant, self.drive, self.controller = sims, p0, drive, controller
        self.plants = list(plants)  # each variant decodes with its own plant (springs, masses, geometry)
        self.n = len(plants)
        self.dt = float(p0.model.opt.timestep)
        self.steps_per_control = steps_per_control
        par = [p.params for p in plants]
        self._friction = Friction(par)
        self._block_mass = np.array([q.block_mass for q in par])
        self._prismatic = any(q.friction_slot > 0 or q.friction_rail > 0 for q in par)
        self._speed = drive.speed
        lead = np.array([p._drive_lead for p in plants])
        self._target0 = None if drive.speed is None else drive.phi0 + lead * drive.speed
        self._t_on = drive.friction_start - 0.5 * self.dt
        self._any_on = self._all_on = False
        self.raw = p0.raw_log(rows + 1, nsim=self.n)
        self.levels = np.zeros((self.n, rows + 1, 4))  # friction levels O, A, slot, rail per step
        self.n_est = rows // steps_per_control + 2  # update rows a chunk can span, as a ring
        self.estimates = np.full((self.n, self.n_est, len(ESTIMATES)), np.nan)
        self.friction_on = np.zeros(self.n, dtype=bool)
        self.diverged = np.zeros(self.n, dtype=bool)
        self.why: list[str | None] = [None] * self.n
        self._stopped = np.zeros(self.n, dtype=np.int64)
        r, sims = self.raw, sims  # row 0: the state at t = 0, whose reactions set the first step's friction
        r.qpos[:, 0], r.qvel[:, 0], r.time[:, 0] = sims.qpos, sims.qvel, sims.time
        r.sensordata[:, 0], r.qacc[:, 0], r.ten_length[:, 0] = sims.sensordata, sims.qacc, sims.ten_length
        r.applied[:, 0] = sims.qfrc_applied[:, p0.dof_O]

    # -- per step ---------------------------------------------------------------------------
    def step(self, i: int, j: int) -> None:
        """Physics step i of the run, logged in raw row j (j - 1 holds the step before).

        Written for N = 1 as much as for N = 1024: a few fused numpy operations a step, the
        friction work skipped while no variant's friction acts, the prismatic friction while
        none has any, the divergence bookkeeping only when a variant diverges."""
        s, p, raw = self.sims, self.plant, self.raw
        t = s.time
        if self._target0 is not None:  # prescribed motion: the drive equality's target, led by its lag
            s.eq_data[:, p.eq_drive, 0] = self._target0 + self._speed * t
        if not self._all_on:
            self.friction_on |= t >= self._t_on
            self._any_on, self._all_on = bool(self.friction_on.any()), bool(self.friction_on.all())
        if self._any_on:
            self._friction_step(j, t)
        if self.controller is not None and i % self.steps_per_control == 0:
            s.ctrl[:, 0] = self.controller.update(t.copy(), s.qpos[:, p.qpos_O].copy())
            est = self.controller.estimates
            self.estimates[:, (i // self.steps_per_control) % self.n_est] = np.stack([est[k] for k in ESTIMATES], -1)
        raw.qpos[:, j] = s.qpos
        raw.qvel[:, j] = s.qvel
        raw.time[:, j] = t
        s.step()
        raw.sensordata[:, j] = s.sensordata
        raw.qacc[:, j] = s.qacc
        raw.ten_length[:, j] = s.ten_length
        raw.applied[:, j] = s.qfrc_applied[:, p.dof_O]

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
        v_after = np.concatenate([raw.qvel[:, j0 + 1:j1 + 1, p.dof_O], s.qvel[:, None, p.dof_O]], axis=1)
        t_after = np.concatenate([raw.time[:, j0 + 1:j1 + 1], s.time[:, None]], axis=1)
        bad = ~(np.abs(v_after) <= self.drive.max_speed[:, None]) | (t_after <= raw.time[:, j0:j1 + 1])
        bad &= ~self.diverged[:, None]
        if not bad.any():
            return
        for k in np.flatnonzero(bad.any(axis=1)):
            r = int(np.argmax(bad[k]))
            reset = t_after[k, r] <= raw.time[k, j0 + r]
            self.why[k] = (f"at t = {raw.time[k, j0 + r]:.4f} s the crank speed is {v_after[k, r]:.4g} rad/s"
                           f"{' (MuJoCo reported a bad acceleration and reset the state)' if reset else ''}")
            self._stopped[k] = i0 + r  # steps kept: 0 .. i0 + r - 1
            self.diverged[k] = True

    def _friction_step(self, j: int, t: np.ndarray) -> None:
        """Eq. 20-21 from the loads of raw row j - 1; the levels are logged in `levels` row j."""
        s, p, raw = self.sims, self.plant, self.raw
        sd, acc = raw.sensordata[:, j - 1], raw.qacc[:, j - 1]
        on = self.friction_on
        lv = self._friction.levels(*p.loads(sd, acc, self._block_mass, prismatic=self._prismatic))
        lv_O, lv_A = lv.O * on, lv.A * on
        s.qfrc_applied[:, p.dof_O] = signed(lv_O + lv_A, s.qvel[:, p.dof_O])  # bearings O and A at O
        self.levels[:, j, 0], self.levels[:, j, 1] = lv_O, lv_A
        if self._prismatic:
            lv_slot, lv_rail = lv.slot * on, lv.rail * on
            s.frictionloss[:, p.dof_slot], s.frictionloss[:, p.dof_rail] = lv_slot, lv_rail
            self.levels[:, j, 2], self.levels[:, j, 3] = lv_slot, lv_rail

    def kept_steps(self, done: int) -> np.ndarray:
        """Steps each variant kept after `done` steps of the batch (a diverged step is not kept)."""
        return np.where(self.diverged, self._stopped, done)

    # -- per chunk --------------------------------------------------------------------------
    def decode(self, k: int, buffers: dict[str, np.ndarray], rows: int, base: int) -> None:
        """Variant k's raw rows 1..rows (run steps base..base+rows-1) into trace columns."""
        plant = self.plants[k]
        raw = self.raw.variant(k)
        plant.decode(raw, buffers, 1, rows + 1)
        sl = slice(1, rows + 1)
        lv, v = self.levels[k, sl], raw.qvel[sl]
        buffers["fric_O"][sl] = signed(lv[:, 0], v[:, plant.dof_O])
        buffers["fric_A"][sl] = signed(lv[:, 1], v[:, plant.dof_O])
        buffers["fric_slot"][sl] = signed(lv[:, 2], v[:, plant.dof_slot])
        buffers["fric_rail"][sl] = signed(lv[:, 3], v[:, plant.dof_rail])
        if self.controller is not None:
            ring = (np.arange(base, base + rows) // self.steps_per_control) % self.n_est
            for c, name in enumerate(ESTIMATES):
                buffers[name][1:rows + 1] = self.estimates[k, ring, c]

    def end_chunk(self, rows: int) -> None:
        """The chunk's last step becomes row 0 of the next; the chunk's levels are cleared."""
        self.raw.copy_row(rows, 0)
        self.levels[:, 1:] = 0.0


def scalar_bank(controller) -> BankController:
    """A one-variant BankController around a scalar controller (controllers.VelocityController)."""
    return _ScalarBank(controller)


class _ScalarBank:
    def __init__(self, c) -> None:
        self._c, self.period, self.estimates = c, c.period, {}

    def update(self, t: np.ndarray, phi: np.ndarray) -> np.ndarray:
        tau = self._c.update(float(t[0]), float(phi[0]))
        self.estimates = {k: np.array([self._c.estimates[k]]) for k in ESTIMATES}
        return np.array([tau])


__all__ = ["ESTIMATES", "Drive", "StepKernel", "scalar_bank"]
