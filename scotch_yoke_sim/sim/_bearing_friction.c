/* The crank's load-dependent bearing friction (eq. 20-21) inside MuJoCo's step.
 *
 * Installed as MuJoCo's passive-force callback (mjcb_passive) by scotch_yoke_sim.sim.native, so a
 * run can step many physics steps in one call (mj_step, Batch.rollout) and still have the
 * friction follow the load step by step. It acts only on models that carry the custom numeric
 * "scotch_yoke_crank_friction" with `armed` set (plant.FRICTION_NUMERIC lists its fields); on any
 * other model it does nothing.
 *
 * The same IEEE double operations, in the same order, as the Python path
 * (Plant.loads_reader, Friction.crank_level, friction.signed): |(u, v)| as sqrt(u u + v v), and
 * built with floating-point contraction off (no fused multiply-add), so both paths give
 * bit-identical runs (tests/test_native.py).
 *
 * When it runs: mj_passive is called after the step's position stage, before its actuation,
 * constraint and acceleration stages, so d->sensordata and d->qacc still hold the outputs of the
 * step before (the reactions of the state at its start), d->qvel and d->time are the step's
 * start. The torque -level sgn(phi') [N m] is written to d->qfrc_applied at joint O, which the
 * acceleration stage of this step reads, and which stays there to be recorded.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>
#include <mujoco/mujoco.h>

static const char NAME[] = "scotch_yoke_crank_friction";

/* fields of the numeric, in order (plant.FRICTION_NUMERIC) */
enum { C_O, C_A, BLOCK_MASS, T_ON, ARMED, DOF_O, FORCE_O, FORCE_SLOT, DOF_SLOT, DOF_RAIL, NFIELD };

void scotch_yoke_passive(const mjModel* m, mjData* d) {
  for (int i = 0; i < m->nnumeric; i++) {
    if (m->numeric_size[i] != NFIELD || strcmp(m->names + m->name_numericadr[i], NAME) != 0) {
      continue;
    }
    const mjtNum* p = m->numeric_data + m->numeric_adr[i];
    if (p[ARMED] == 0) {
      return;
    }
    const int dof_O = (int)p[DOF_O], o = (int)p[FORCE_O], s = (int)p[FORCE_SLOT];
    const int slot = (int)p[DOF_SLOT], rail = (int)p[DOF_RAIL];
    const mjtNum* x = d->sensordata;
    const mjtNum* a = d->qacc;
    const mjtNum m2 = p[BLOCK_MASS];
    /* in-plane |F01| at O and |F21| at A, Newton for the block (Plant.loads_reader) */
    const mjtNum F01 = sqrt(x[o] * x[o] + x[o + 1] * x[o + 1]);
    const mjtNum F21_x = x[s] - m2 * a[slot], F21_y = x[s + 1] - m2 * a[rail];
    const mjtNum F21 = sqrt(F21_x * F21_x + F21_y * F21_y);
    /* eq. 20-21: both bearings' torque levels at O (Friction.crank_level), acting from t_on */
    const mjtNum level = (p[C_O] * F01 + p[C_A] * F21) * (d->time >= p[T_ON] ? 1.0 : 0.0);
    const mjtNum v = d->qvel[dof_O];
    d->qfrc_applied[dof_O] = v != 0 ? -copysign(level, v) : 0.0; /* friction.signed */
    return;
  }
}

/* the MuJoCo headers this was compiled against: the structs' layout must be the library's */
int scotch_yoke_header_version(void) { return mjVERSION_HEADER; }

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_bearing_friction",
                                    "The crank bearing friction as a MuJoCo callback (C); "
                                    "loaded with ctypes by scotch_yoke_sim.sim.native.", -1, NULL};

PyMODINIT_FUNC PyInit__bearing_friction(void) { return PyModule_Create(&module); }
