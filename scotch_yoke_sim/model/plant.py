"""The Scotch yoke in MuJoCo: the MJCF model edited from `Params`, compiled, and measured.

`Plant` compiles the MJCF that scotch_yoke_sim.model.spec edits from the parameters (or, made on a
template of its geometry, holds only the fields its parameters change) and resolves every name
to an index once. The step kernel (scotch_yoke_sim.sim.kernel) drives it through three
inputs: the prescribed crank angle (the `drive` joint equality, for constant-speed runs), the
motor torque (closed-loop runs) and the dry-friction torques of the joints; it logs the outputs
raw per step into a `RawLog`, which `decode` turns into trace columns in chunks, and the
friction reads the reactions through `loads`.

Where each reaction comes from (signs: F_ji is the force of link j on link i, world axes). A
force or torque sensor reports the parent body's force on the site's body, in the site's frame
(MuJoCo's cfrc_int), and MuJoCo 4's mj_rnePostConstraint counts connect forces and spatial-tendon
spring forces as external forces on the bodies, so the sensors report the joint reactions proper:
- F01: force sensor at site O (frame on crank), rotated from the crank's frame to world.
- F23: force sensor at the block (yoke on block), negated.
- F21: Newton's law for the block, which does not rotate: m2 (a_block - g) = -F21 - F23, with
  a_block = (slot, rail) accelerations; it equals the connect equality A's constraint force.
- F03, M03: force and torque sensors at the yoke's rail site (frame on yoke).
- input torque: the torque sensor at O (about z) carries every joint-space torque on the crank:
  drive equality or motor, plus the bearing friction applied at O; the friction is applied by the
  step kernel itself (as `set_friction`), so the input torque is the sensor's minus it.
Nothing is read from MuJoCo's constraint rows (efc_*), so the same decoding serves a
mujoco.batch.Batch, which does not expose them.
"""

from __future__ import annotations

import math
from typing import Callable

import mujoco
import numpy as np

from . import plugin, resources
from .friction import signed
from .numerics import Numerics
from .params import Params
from .spec import (FRICTION_FIELDS, FRICTION_NUMERIC, _numeric, _parsed, build_spec, crank_inertial, drawn_scale,
                   drawn_spring_lengths, geometry_key)
from .trace import SPRING_NAMES

__all__ = ["FRICTION_FIELDS", "FRICTION_NUMERIC", "Numerics", "Plant", "RawLog", "build_spec", "geometry_key"]


class Plant:
    """A compiled Scotch yoke with its names resolved to indices.

    Made with `template` (a Plant of the same `geometry_key`, numerics and MJCF), it is not
    compiled: it shares the template's model and data (its structure and indices) and holds in
    `fields` its own values of the model fields its parameters change (masses, the crank's centre
    of mass and inertia, the springs' stiffness and free length, the plugin's numeric), which a
    batch sets per simulation (sim.backends.BatchSim, then mj_setConst per simulation for the
    fields derived from them). Such a plant is for a batch: `start` records its initial state
    (`initial`) in the shared data, which the batch copies before the next plant is started."""

    def __init__(self, params: Params, numerics: Numerics = Numerics(), model_xml: str | None = None,
                 template: "Plant | None" = None) -> None:
        if template is not None:
            self._from_template(params, numerics, model_xml, template)
            return
        self.params = params
        self.numerics = numerics
        self._model_xml = model_xml
        self._template: Plant | None = None
        self.fields: dict[str, np.ndarray] = {}  # (a compiled plant's fields are its model's)
        self.initial: dict[str, np.ndarray] | None = None
        self.spec = build_spec(params, numerics, model_xml)
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        self._xml: str | None = None
        m = self.model
        self.qpos_O, self.qpos_rail, self.qpos_slot = (m.joint(n).qposadr[0] for n in ("O", "rail", "slot"))
        self.dof_O, self.dof_rail, self.dof_slot = (m.joint(n).dofadr[0] for n in ("O", "rail", "slot"))
        self.eq_A, self.eq_drive = m.equality("A").id, m.equality("drive").id
        self.site_O, self.site_block, self.site_rail = (m.site(n).id for n in ("O", "block_centre", "rail"))
        self.bodies = np.array([m.body(n).id for n in ("crank", "block", "yoke")])
        self.block_x0 = float(m.body("block").pos[0])
        tc, dampratio = m.eq_solref[self.eq_drive]
        self._drive_lead = 2.0 * tc * dampratio**2  # b / k of the drive equality [s]
        self.tendons = np.array([m.tendon(f"spring_{n}").id for n in SPRING_NAMES])
        self._spring_k = m.tendon_stiffness[self.tendons].copy()
        self._spring_free = m.tendon_lengthspring[self.tendons, 0].copy()
        self._spring_drawn: np.ndarray | None = None  # drawn lengths, scaled (for plants made on this one)
        adr = {n: m.sensor(n).adr[0] for n in ("force_O", "torque_O", "force_slot", "force_rail", "torque_rail",
                                                "motor_torque", "crank_angle")}
        self._gravity = m.opt.gravity.copy()
        self._s_force_O = slice(adr["force_O"], adr["force_O"] + 3)
        self._s_torque_O = slice(adr["torque_O"], adr["torque_O"] + 3)
        self._s_force_slot = slice(adr["force_slot"], adr["force_slot"] + 3)
        self._s_force_rail = slice(adr["force_rail"], adr["force_rail"] + 3)
        self._s_torque_rail = slice(adr["torque_rail"], adr["torque_rail"] + 3)
        self._s_length = np.array([m.sensor(f"length_{n}").adr[0] for n in SPRING_NAMES])
        self._load_index = (int(adr["force_O"]), int(adr["force_slot"]), int(adr["force_rail"]),
                            int(adr["torque_rail"]), int(self.dof_slot), int(self.dof_rail))
        self.friction_numeric = adr_f = int(m.numeric_adr[m.numeric(FRICTION_NUMERIC).id])
        m.numeric_data[adr_f:adr_f + len(FRICTION_FIELDS)] = _numeric(params)
        instance = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_PLUGIN, plugin.INSTANCE)
        self.has_plugin = instance >= 0  # the friction plugin: its state holds the torque it applied
        self.plugin_state_adr = int(m.plugin_stateadr[instance]) if self.has_plugin else -1

    def _from_template(self, params: Params, numerics: Numerics, model_xml: str | None, template: "Plant") -> None:
        template = template._template or template  # (the compiled one)
        if (geometry_key(params), numerics, model_xml) != (geometry_key(template.params), template.numerics,
                                                            template._model_xml):
            raise ValueError("a plant's template must have its geometry_key, numerics and MJCF")
        self.__dict__.update(template.__dict__)  # structure and indices; the shared model, data and spec
        self.params, self._template, self._xml, self.initial = params, template, None, None
        if template._spring_drawn is None:
            spec = _parsed(model_xml if model_xml is not None else resources.model_xml())
            template._spring_drawn = np.array(drawn_spring_lengths(spec, drawn_scale(spec, params)))
        m, crank, block, yoke = template.model, *template.bodies
        mass, ipos, inertia = m.body_mass.copy(), m.body_ipos.copy(), m.body_inertia.copy()
        mass[crank], mass[block], mass[yoke] = params.crank_mass, params.block_mass, params.yoke_mass  # as build_spec
        ipos[crank], inertia[crank] = crank_inertial(params)
        stiffness, lengthspring = m.tendon_stiffness.copy(), m.tendon_lengthspring.copy()
        self._spring_k = np.array(params.spring_stiffnesses, dtype=float)
        self._spring_free = template._spring_drawn - np.array(params.spring_gaps, dtype=float)
        stiffness[self.tendons], lengthspring[self.tendons, 0] = self._spring_k, self._spring_free
        numeric = m.numeric_data.copy()
        numeric[self.friction_numeric:self.friction_numeric + len(FRICTION_FIELDS)] = _numeric(params)
        armature = m.dof_armature.copy()
        armature[self.dof_O] = params.drive_inertia  # as build_spec
        self.fields = {"body_mass": mass, "body_ipos": ipos, "body_inertia": inertia, "tendon_stiffness": stiffness,
                       "tendon_lengthspring": lengthspring, "numeric_data": numeric, "dof_armature": armature}

    def field(self, name: str) -> np.ndarray:
        """This plant's value of model field `name`: its own (`fields`) or its model's."""
        value = self.fields.get(name)
        return getattr(self.model, name) if value is None else value

    @property
    def xml(self) -> str:
        """The compiled model's MJCF (MjSpec's output after the parameters were applied), made
        when first asked for: a sweep's plants never need it."""
        if self._xml is None:
            spec = self.spec if self._template is None else build_spec(self.params, self.numerics, self._model_xml)
            self._xml = spec.to_xml()
        return self._xml

    @property
    def spring_stiffnesses(self) -> np.ndarray:
        """Each spring tendon's stiffness in the compiled model [N/m], (4,) in SPRING_NAMES order."""
        return self._spring_k.copy()

    @property
    def spring_free_lengths(self) -> np.ndarray:
        """Each spring's free length in the compiled model [m], (4,) in SPRING_NAMES order: it
        pushes only when shorter."""
        return self._spring_free.copy()

    @property
    def spring_arms(self) -> np.ndarray:
        """Each spring's line of action on the yoke: its x off the rail axis [m] (left < 0),
        (4,) in SPRING_NAMES order; the moment arm of a left/right mismatch (analytic.rail_moment)."""
        m = self.model
        return np.array([m.site_pos[m.site(f"yoke_{n}").id][0] for n in SPRING_NAMES])

    # State and inputs -------------------------------------------------------------------
    def set_state(self, phi: float, dphi: float, t: float = 0.0) -> None:
        """Put the mechanism at crank angle phi [rad] and speed dphi [rad/s], loop closed."""
        l = self.params.crank_length
        d = self.data
        mujoco.mj_resetData(self.model, d)
        d.time = t
        d.qpos[self.qpos_O] = phi
        d.qpos[self.qpos_rail] = l * math.sin(phi)  # eq. 2
        d.qpos[self.qpos_slot] = l * math.cos(phi) - self.block_x0
        d.qvel[self.dof_O] = dphi
        d.qvel[self.dof_rail] = l * dphi * math.cos(phi)  # eq. 3
        d.qvel[self.dof_slot] = -l * dphi * math.sin(phi)
        self.prescribe(phi)
        mujoco.mj_forward(self.model, d)

    def start(self, phi0: float, dphi0: float, speed: float | None) -> None:
        """The state a run starts from: crank at phi0 [rad] turning at dphi0 [rad/s], driven at
        the prescribed `speed` [rad/s] (None: released, for the motor), no friction yet."""
        self.set_state(phi0, dphi0)
        self.prescribe(phi0 if speed is not None else None, speed or 0.0)
        self.set_friction(0.0)
        mujoco.mj_forward(self.model, self.data)
        self.initial = {name: np.array(value) for name, value in self.state_inputs().items()}  # (copies)

    def state_inputs(self) -> dict[str, np.ndarray]:
        """What a batch copies of this plant's current state and inputs (views): time, qpos, qvel,
        ctrl, qfrc_applied, eq_active, and the model's eq_data and dof_frictionloss."""
        d, m = self.data, self.model
        return {"time": d.time, "qpos": d.qpos, "qvel": d.qvel, "ctrl": d.ctrl, "qfrc_applied": d.qfrc_applied,
                "eq_active": d.eq_active, "eq_data": m.eq_data, "dof_frictionloss": m.dof_frictionloss}

    def prescribe(self, phi: float | None, speed: float = 0.0) -> None:
        """Drive the crank to angle phi [rad], moving at `speed` [rad/s], through the drive
        equality; None releases it.

        MuJoCo's equality sees a fixed target, so its reference acceleration -b v - k r brakes
        a crank that follows a moving one until it lags by r = (b / k) v. The target is led by
        that lag (b / k = 2 tc dampratio^2 for solimp dmin = dmax): the crank then turns at
        `speed` from the first step instead of being braked to find it. (The loop-closing
        equality A still settles into its own steady violation over the first ~2 ms: up to
        3 % in |F01| there, which is why studies analyse a later revolution.)
        """
        if phi is None:
            self.data.eq_active[self.eq_drive] = 0
        else:
            self.data.eq_active[self.eq_drive] = 1
            self.model.eq_data[self.eq_drive, 0] = phi + self._drive_lead * speed

    def set_friction(self, crank: float, slot: float = 0.0, rail: float = 0.0) -> float:
        """Friction levels for the next step [N m at joint O; N on slot and rail]; returns the
        signed torque applied at O [N m].

        The bearing friction on the crank (joints O and A together: the block does not rotate,
        so the pin bearing A turns at the crank's speed and its torque acts exactly like one at
        O) is applied as a torque -level sgn(phi') at O (eq. 20), from the speed at the step's
        start. At speed this is what MuJoCo's saturated dry-friction row gives; applying it
        ourselves keeps the input torque measurable (the sensor at O minus this) without the
        solver's rows. Slot and rail use MuJoCo's frictionloss (dry friction opposing their
        motion with at most the level). The step kernel (scotch_yoke_sim.sim.kernel) does the same
        per step, over arrays of variants.
        """
        applied = signed(crank, float(self.data.qvel[self.dof_O]))
        self.data.qfrc_applied[self.dof_O] = applied
        fl = self.model.dof_frictionloss
        fl[self.dof_slot], fl[self.dof_rail] = slot, rail
        return applied

    # Measurements -----------------------------------------------------------------------
    def raw_log(self, n: int, nsim: int | None = None) -> "RawLog":
        """Preallocated raw per-step buffers for n steps, of one simulation or, with `nsim`,
        of a batch of this model's layout (filled by the step kernel, scotch_yoke_sim.sim.kernel)."""
        return RawLog(n, self.model, nsim)

    def loads(self, sensordata, qacc, block_mass: float | np.ndarray | None = None, prismatic: bool = True) -> tuple:
        """What the friction needs from one step's outputs: in-plane |F01| and |F21| [N] (Newton
        for the block, of mass `block_mass` [kg], default this plant's), and with `prismatic` the
        slot's normal force |(F23_y, F23_z)| [N], the rail's load |(F03_x, F03_z)| [N] and |M03|
        [N m] (else zeros). One step as 1-D arrays (nsensordata,), (nv,): numbers out; or
        arrays (..., nsensordata), (..., nv): arrays (...) out (a batch's step, a chunk's rows)."""
        if sensordata.ndim == 1:
            return self.loads_reader(sensordata, qacc, block_mass, prismatic)()
        return self.loads_reader(np.moveaxis(sensordata, -1, 0), np.moveaxis(qacc, -1, 0), block_mass, prismatic)()

    def loads_reader(self, sensordata, qacc, block_mass: float | np.ndarray | None = None,
                     prismatic: bool = True) -> Callable[[], tuple]:
        """`loads` as a function of no arguments that reads the arrays it was given whenever it
        is called (the step kernel reads the simulations' live outputs every step with it).

        `sensordata[i]`, `qacc[i]` must give entry i: of one simulation's 1-D arrays (numbers,
        in plain Python math: numpy costs a microsecond an operation on one value), or of
        arrays indexed by entry first (columns over a batch's variants or a chunk's rows). The
        same lines serve both."""
        one = sensordata.ndim == 1
        sqrt = math.sqrt if one else np.sqrt
        o, s, r, m, slot, rail = self._load_index
        m2 = self.params.block_mass if block_mass is None else block_mass

        def read() -> tuple:
            # one simulation: its rows as lists of Python floats (arithmetic on numpy scalars
            # costs 5 times as much); a batch's columns as they are
            x, a = (sensordata.tolist(), qacc.tolist()) if one else (sensordata, qacc)
            # |(u, v)| as sqrt(u u + v v): the same IEEE operations on numbers and on arrays, so
            # a single run and a batch give bit-identical friction (hypot differs by an ulp)
            F01 = sqrt(x[o] * x[o] + x[o + 1] * x[o + 1])
            F21_x, F21_y = x[s] - m2 * a[slot], x[s + 1] - m2 * a[rail]
            F21 = sqrt(F21_x * F21_x + F21_y * F21_y)
            if not prismatic:
                return F01, F21, 0.0, 0.0, 0.0
            N_slot = sqrt(x[s + 1] * x[s + 1] + x[s + 2] * x[s + 2])
            N_rail = sqrt(x[r] * x[r] + x[r + 2] * x[r + 2])
            return F01, F21, N_slot, N_rail, abs(x[m + 2])

        return read

    def decode(self, raw: "RawLog", buffers: dict[str, np.ndarray], start: int, stop: int) -> None:
        """Turn raw rows start:stop into trace columns (world axes, the paper's signs)."""
        sl = slice(start, stop)
        q, v, sd = raw.qpos[sl], raw.qvel[sl], raw.sensordata[sl]
        phi = q[:, self.qpos_O]
        buffers["t"][sl] = raw.time[sl]
        buffers["phi"][sl] = phi
        buffers["dphi"][sl] = v[:, self.dof_O]
        buffers["ddphi"][sl] = raw.qacc[sl, self.dof_O]
        buffers["s"][sl] = q[:, self.qpos_rail]
        buffers["ds"][sl] = v[:, self.dof_rail]
        buffers["block_x"][sl] = q[:, self.qpos_slot] + self.block_x0
        # the site O turns with the crank about z; block and yoke never rotate (slide joints)
        c, s = np.cos(phi), np.sin(phi)
        fo, fs = sd[:, self._s_force_O], sd[:, self._s_force_slot]
        buffers["F01"][sl] = np.stack([c * fo[:, 0] - s * fo[:, 1], s * fo[:, 0] + c * fo[:, 1], fo[:, 2]], axis=1)
        buffers["F23"][sl] = -fs
        a_block = np.stack([raw.qacc[sl, self.dof_slot], raw.qacc[sl, self.dof_rail], np.zeros(stop - start)], axis=1)
        buffers["F21"][sl] = fs - self.params.block_mass * (a_block - self._gravity)  # Newton for the block
        buffers["F03"][sl] = sd[:, self._s_force_rail]
        buffers["M03"][sl] = sd[:, self._s_torque_rail][:, 2]
        buffers["tau"][sl] = sd[:, self._s_torque_O][:, 2] - raw.applied[sl]  # drive or motor
        if self.params.drive_inertia:  # the motor turns its rotor too: the armature's J_d phi'' (not in the sensor)
            buffers["tau"][sl] += self.params.drive_inertia * raw.qacc[sl, self.dof_O]
        buffers["fric_total"][sl] = raw.applied[sl]
        length = sd[:, self._s_length]  # the springs' tendonpos sensors: their ten_length
        buffers["spring_length"][sl] = length
        buffers["spring_force"][sl] = self._spring_k * np.maximum(self._spring_free - length, 0.0)

    def geometry(self) -> dict:
        """Dimensions for drawing the mechanism [m] (recorders' 3D views)."""
        m = self.model
        gsize = lambda name: m.geom(name).size  # noqa: E731
        frame_anchors = [m.site_pos[m.site(f"seat_{n}").id].tolist() for n in SPRING_NAMES]
        yoke_anchors = [m.site_pos[m.site(f"yoke_{n}").id].tolist() for n in SPRING_NAMES]
        bar_upper = m.geom("yoke_bar_upper")
        return {
            "crank_length": self.params.crank_length,
            "pin_radius": float(gsize("crank_pin")[0]),
            "block_half_size": gsize("block")[:2].tolist(),
            "yoke_half_size": [float(gsize("yoke_end_right")[0] + m.geom("yoke_end_right").pos[0]),
                               float(bar_upper.pos[1] + bar_upper.size[1])],
            "slot_half_length": float(m.geom("yoke_end_right").pos[0] - gsize("yoke_end_right")[0]),
            "rail_half_length": float(m.geom("rail_bushing_upper").pos[1]),
            "spring_frame_anchors": frame_anchors,
            "spring_yoke_anchors": yoke_anchors,
            "spring_names": list(SPRING_NAMES),
            "spring_free_length": float(self._spring_free[0]),
        }


class RawLog:
    """MuJoCo's raw per-step outputs (and the friction torque applied), copied once per step;
    `Plant.decode` makes them columns. Rows of one simulation, or with `nsim` (nsim, n, ...)
    arrays for a batch, whose `variant(k)` is simulation k's RawLog (views). `state` holds
    (time, qpos, qvel) side by side, as MuJoCo's mj_getState writes them; `time`, `qpos` and
    `qvel` are views of it."""

    FIELDS = ("state", "qacc", "sensordata", "applied")

    def __init__(self, n: int, model: mujoco.MjModel | None, nsim: int | None = None) -> None:
        if model is None:  # filled by variant()
            return
        lead = (n,) if nsim is None else (nsim, n)
        nq, nv = model.nq, model.nv
        self.state = np.zeros((*lead, 1 + nq + nv))
        self.qacc = np.zeros((*lead, nv))
        self.sensordata = np.zeros((*lead, model.nsensordata))
        self.applied = np.zeros(lead)  # bearing friction torque applied at O [N m]
        self._views(nq)

    def _views(self, nq: int) -> None:
        self.time = self.state[..., 0]
        self.qpos = self.state[..., 1:1 + nq]
        self.qvel = self.state[..., 1 + nq:]

    def variant(self, k: int) -> "RawLog":
        """Simulation k's rows of a batch's log (views)."""
        out = RawLog(0, None)
        for name in self.FIELDS:
            setattr(out, name, getattr(self, name)[k])
        out._views(self.qpos.shape[-1])
        return out

    def copy_row(self, src: int, dst: int) -> None:
        """Copy row src to row dst (the last step of a chunk becomes the next chunk's row 0)."""
        for name in self.FIELDS:
            arr = getattr(self, name)
            if name == "applied":  # (..., n)
                arr[..., dst] = arr[..., src]
            else:  # (..., n, width)
                arr[..., dst, :] = arr[..., src, :]
