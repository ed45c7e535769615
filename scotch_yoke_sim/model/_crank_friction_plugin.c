/* The Scotch yoke's per-step inputs as a MuJoCo engine plugin: the crank's load-dependent bearing
 * friction (eq. 20-21), the slot's and rail's load-dependent dry friction and the prescribed drive.
 *
 * A passive-force plugin ("scotch_yoke.crank_friction", the name it had when it held the crank's
 * friction alone), registered when this library is loaded (mujoco.mj_loadPluginLibrary;
 * scotch_yoke_sim.model.plugin does it, and so does `import mujoco` through the package's
 * "mujoco.plugins" entry point). A model carries it as
 *
 *   <extension>
 *     <plugin plugin="scotch_yoke.crank_friction">
 *       <instance name="crank_friction"><config key="numeric" value="scotch_yoke_crank_friction"/></instance>
 *     </plugin>
 *   </extension>
 *   <custom><numeric name="scotch_yoke_crank_friction" data="c_O c_A block_mass t_on armed
 *                                                           mu_slot mu_rail b driven target0 speed"/></custom>
 *
 * so the friction and the drive act wherever the model is stepped: mj_step, mujoco.batch, rollout,
 * the viewer. The numeric's fields (model.plant.FRICTION_FIELDS) are model fields read at every
 * step, so they can be set after compiling and per simulation of a batch: c_O, c_A [m] the
 * bearings' torque per newton of load (eq. 21), block_mass [kg], t_on [s] when the friction
 * starts, armed (0: no friction applied; the package's per-step Python path applies it itself
 * then), mu_slot, mu_rail the prismatic joints' friction coefficients, b [m] the rail's guide
 * spacing, driven (1: the drive equality's target moves as target0 [rad] + speed [rad/s] t). A
 * numeric of the first five fields only (models written by earlier releases) is the crank's
 * friction alone. Config keys, resolved once per mjData: numeric (required), joint (default "O"),
 * slot, rail (the block's and the yoke's slide joints), force_O, force_slot, force_rail (3-D force
 * sensors at O, the block and the rail), torque_rail (the rail's 3-D torque sensor), drive (the
 * joint equality that prescribes the crank angle).
 *
 * When it runs: `compute` in mj_passive, after the step's position stage and before its
 * actuation, constraint and acceleration stages, so d->sensordata and d->qacc still hold the step
 * before's outputs (the reactions of the state at the step's start) and d->qvel, d->time the
 * step's start. The torque -level sgn(phi') [N m] is added to d->qfrc_passive at joint O and kept
 * in plugin_state[0] (the torque applied in the last step, for the recordings; it plays no part
 * in the dynamics). `advance`, at the end of the step, sets the next step's drive target and
 * prismatic friction levels (model fields, which the position stage reads).
 *
 * The same IEEE double operations, in the same order, as the Python path (Plant.loads_reader,
 * Friction.crank_level, Friction.levels, friction.signed, StepKernel.step), built with
 * floating-point contraction off: both give bit-identical runs (tests/model/test_plugin.py,
 * tests/sim/test_kernel.py) as long as nothing else puts a passive force on joint O (MuJoCo then
 * sums qfrc_passive + qfrc_applied in another order than the Python path).
 */
#include <math.h>
#include <string.h>
#include <mujoco/mujoco.h>

#define PLUGIN_NAME "scotch_yoke.crank_friction"

enum { A_NUMERIC, A_JOINT, A_SLOT, A_RAIL, A_FORCE_O, A_FORCE_SLOT, A_FORCE_RAIL, A_TORQUE_RAIL, A_DRIVE, NATTR };
static const char* const ATTRIBUTES[NATTR] = {"numeric", "joint", "slot", "rail", "force_O", "force_slot",
                                              "force_rail", "torque_rail", "drive"};
/* model.plant.FRICTION_FIELDS; a numeric of the first NFIELD_CRANK only (models written before the
   drive and the prismatic friction moved here) gets the crank friction alone */
enum { N_C_O, N_C_A, N_BLOCK_MASS, N_T_ON, N_ARMED, NFIELD_CRANK = N_ARMED + 1,
       N_MU_SLOT = NFIELD_CRANK, N_MU_RAIL, N_RAIL_B, N_DRIVEN, N_DRIVE_TARGET0, N_DRIVE_SPEED, NFIELD };

typedef struct {
  int numeric, nfield;            /* the numeric's id and its size */
  int dof_O, dof_slot, dof_rail;  /* dof addresses */
  int force_O, force_slot;        /* sensordata addresses of the 3-D force sensors at O and the block */
  int force_rail, torque_rail;    /* and of the rail's force and torque sensors (-1: not in the model) */
  int eq_drive;                   /* the drive equality's id (-1: none) */
} Friction;

static const char* config(const mjModel* m, int instance, int attr, const char* dflt) {
  const char* v = mj_getPluginConfig(m, instance, ATTRIBUTES[attr]);
  return (v && v[0]) ? v : dflt;
}

static int dof_of(const mjModel* m, const char* name, int type) {
  int j = mj_name2id(m, mjOBJ_JOINT, name);
  if (j < 0 || m->jnt_type[j] != type) {
    mju_warning(PLUGIN_NAME ": no %s joint named '%s'", type == mjJNT_HINGE ? "hinge" : "slide", name);
    return -1;
  }
  return m->jnt_dofadr[j];
}

static int sensor_3d(const mjModel* m, const char* name, int type) {
  int s = mj_name2id(m, mjOBJ_SENSOR, name);
  if (s < 0 || m->sensor_type[s] != type || m->sensor_dim[s] != 3) {
    mju_warning(PLUGIN_NAME ": no 3-D %s sensor named '%s'", type == mjSENS_FORCE ? "force" : "torque", name);
    return -1;
  }
  return m->sensor_adr[s];
}

static int nstate(const mjModel* m, int instance) { return 1; }

static int init(const mjModel* m, mjData* d, int instance) {
  Friction f;
  const char* numeric = config(m, instance, A_NUMERIC, "");
  f.numeric = numeric[0] ? mj_name2id(m, mjOBJ_NUMERIC, numeric) : -1;
  f.nfield = f.numeric < 0 ? 0 : m->numeric_size[f.numeric];
  if (f.nfield != NFIELD_CRANK && f.nfield < NFIELD) {
    mju_warning(PLUGIN_NAME ": config numeric='%s' must name a custom numeric of %d (or %d) fields", numeric,
                NFIELD, NFIELD_CRANK);
    return -1;
  }
  f.dof_O = dof_of(m, config(m, instance, A_JOINT, "O"), mjJNT_HINGE);
  f.dof_slot = dof_of(m, config(m, instance, A_SLOT, "slot"), mjJNT_SLIDE);
  f.dof_rail = dof_of(m, config(m, instance, A_RAIL, "rail"), mjJNT_SLIDE);
  f.force_O = sensor_3d(m, config(m, instance, A_FORCE_O, "force_O"), mjSENS_FORCE);
  f.force_slot = sensor_3d(m, config(m, instance, A_FORCE_SLOT, "force_slot"), mjSENS_FORCE);
  if (f.dof_O < 0 || f.dof_slot < 0 || f.dof_rail < 0 || f.force_O < 0 || f.force_slot < 0) return -1;
  f.force_rail = f.torque_rail = f.eq_drive = -1;
  if (f.nfield >= NFIELD) { /* the prismatic friction and the drive */
    f.force_rail = sensor_3d(m, config(m, instance, A_FORCE_RAIL, "force_rail"), mjSENS_FORCE);
    f.torque_rail = sensor_3d(m, config(m, instance, A_TORQUE_RAIL, "torque_rail"), mjSENS_TORQUE);
    const char* drive = config(m, instance, A_DRIVE, "drive");
    f.eq_drive = mj_name2id(m, mjOBJ_EQUALITY, drive);
    if (f.eq_drive >= 0 && m->eq_type[f.eq_drive] != mjEQ_JOINT) {
      mju_warning(PLUGIN_NAME ": the drive '%s' must be a joint equality", drive);
      return -1;
    }
    if (f.force_rail < 0 || f.torque_rail < 0 || f.eq_drive < 0) return -1;
  }
  Friction* p = (Friction*)mju_malloc(sizeof(Friction));
  if (!p) return -1;
  *p = f;
  d->plugin_data[instance] = (uintptr_t)p;
  return 0;
}

static void destroy(mjData* d, int instance) {
  mju_free((void*)d->plugin_data[instance]);
  d->plugin_data[instance] = 0;
}

static void reset(const mjModel* m, mjtNum* plugin_state, void* plugin_data, int instance) {
  plugin_state[0] = 0;
}

static void compute(const mjModel* m, mjData* d, int instance, int capability_bit) {
  const Friction* f = (const Friction*)d->plugin_data[instance];
  const mjtNum* p = m->numeric_data + m->numeric_adr[f->numeric];
  mjtNum* applied = d->plugin_state + m->plugin_stateadr[instance];
  if (p[N_ARMED] == 0) {
    applied[0] = 0;
    return;
  }
  const mjtNum* x = d->sensordata; /* the acc-stage force sensors: still the step before's */
  const mjtNum* a = d->qacc;       /* the step before's */
  const int o = f->force_O, s = f->force_slot;
  const mjtNum m2 = p[N_BLOCK_MASS];
  /* in-plane |F01| at O and |F21| at A, Newton for the block (Plant.loads_reader) */
  const mjtNum F01 = sqrt(x[o] * x[o] + x[o + 1] * x[o + 1]);
  const mjtNum F21_x = x[s] - m2 * a[f->dof_slot], F21_y = x[s + 1] - m2 * a[f->dof_rail];
  const mjtNum F21 = sqrt(F21_x * F21_x + F21_y * F21_y);
  /* eq. 20-21: both bearings' torque levels at O (Friction.crank_level), acting from t_on */
  const mjtNum level = (p[N_C_O] * F01 + p[N_C_A] * F21) * (d->time >= p[N_T_ON] ? 1.0 : 0.0);
  const mjtNum v = d->qvel[f->dof_O];
  const mjtNum torque = v != 0 ? -copysign(level, v) : 0.0; /* friction.signed */
  d->qfrc_passive[f->dof_O] += torque;
  applied[0] = torque;
}

/* After each step (mj_advance: the state and the time are the next step's, the sensors and qacc
 * still this step's outputs, i.e. the next step's "step before"): the next step's inputs that
 * are model fields, as the Python path sets them before the step (StepKernel.step):
 * - the drive equality's target, target0 + speed t (the prescribed crank angle, led by its lag);
 * - the slot's and rail's dry-friction levels, MuJoCo's dof_frictionloss, from this step's loads
 *   (Plant.loads_reader, Friction.levels): mu_slot |(F23_y, F23_z)| and
 *   mu_rail (|(F03_x, F03_z)| + 2 |M03| / b), both from t_on.
 * They are written into the model the step is given (the simulation's own, or a batch's
 * per-simulation fields), as the Python path writes them: what a model field is for here. */
static void advance(const mjModel* m, mjData* d, int instance) {
  const Friction* f = (const Friction*)d->plugin_data[instance];
  if (f->nfield < NFIELD) return;
  const mjtNum* p = m->numeric_data + m->numeric_adr[f->numeric];
  mjModel* next = (mjModel*)m;  /* the next step's inputs */
  if (p[N_DRIVEN] != 0) {
    next->eq_data[mjNEQDATA * f->eq_drive] = p[N_DRIVE_TARGET0] + p[N_DRIVE_SPEED] * d->time;
  }
  if (p[N_ARMED] != 0 && (p[N_MU_SLOT] != 0 || p[N_MU_RAIL] != 0)) {
    const mjtNum* x = d->sensordata;
    const int s = f->force_slot, r = f->force_rail, t = f->torque_rail;
    const mjtNum on = d->time >= p[N_T_ON] ? 1.0 : 0.0;
    const mjtNum N_slot = sqrt(x[s + 1] * x[s + 1] + x[s + 2] * x[s + 2]);
    const mjtNum N_rail = sqrt(x[r] * x[r] + x[r + 2] * x[r + 2]);
    const mjtNum M03 = fabs(x[t + 2]);
    next->dof_frictionloss[f->dof_slot] = p[N_MU_SLOT] * N_slot * on;
    next->dof_frictionloss[f->dof_rail] = p[N_MU_RAIL] * (N_rail + 2 * M03 / p[N_RAIL_B]) * on;
  }
}

/* the MuJoCo headers this was compiled against: the structs' layout must be the library's */
int scotch_yoke_plugin_header_version(void) { return mjVERSION_HEADER; }

mjPLUGIN_LIB_INIT(scotch_yoke_crank_friction) {
  if (mj_version() != mjVERSION_HEADER) { /* the mjpPlugin / mjModel layout could differ: not registered */
    return;                               /* (model.plugin.why_not() names both versions) */
  }
  int slot = -1;
  const mjpPlugin* existing = mjp_getPlugin(PLUGIN_NAME, &slot);
  if (existing) { /* registered already (by another copy of this library: registering again is an error) */
    return;
  }
  mjpPlugin plugin;
  mjp_defaultPlugin(&plugin);
  plugin.name = PLUGIN_NAME;
  plugin.capabilityflags |= mjPLUGIN_PASSIVE;
  plugin.nattribute = NATTR;
  plugin.attributes = ATTRIBUTES;
  plugin.nstate = nstate;
  plugin.init = init;
  plugin.destroy = destroy;
  plugin.reset = reset;
  plugin.compute = compute;
  plugin.advance = advance;
  mjp_registerPlugin(&plugin);
}
