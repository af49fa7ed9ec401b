/* The native physics tick of sim/native.py in C: MuJoCo's mjcb_control running the wheel PID
 * (sim.control.WheelPID.update) and the per-step contact check (sim.robot.QBot.touching_obstacle).
 *
 * Built by `make setup` (python -m sim.native_c) with -O2 -ffp-contract=off and no -ffast-math: every double
 * operation is the one of the Python code, in the same order, with no fused multiply-add, so the two loops give
 * the same trajectories bit for bit (tests/test_native.py). mjData's fields are read through MuJoCo's own
 * headers (those of the installed wheel), not at hard-coded offsets.
 *
 * The state is the table of slots that sim/native.py owns (CAPACITY rows of WORDS 8-byte words, keyed by the
 * mjData address); iaco_dwa_native_init hands over its address. The word indices below are the ones of
 * sim/native.py: iaco_dwa_native_words reports them, and Python uses this library only if they match. */
#include <stddef.h>
#include <stdint.h>

#include <mujoco/mujoco.h>

#define CAPACITY 256
#define WORDS 32

/* the words of a slot (ints as int64, the rest double); two each for DOF..HI (left, right) */
enum {
  DATA = 0, ACTIVE = 1, PID = 2, CHECK = 3, FOUND_TIME = 4, CALLS = 5, DOF = 6, ACT = 8, HAS_LAST = 10,
  QVEL = 12, CTRL = 13, KIND = 14, NGEOM = 15, TARGET = 16, INTEGRAL = 18, LAST = 20, LO = 22, HI = 24,
  KP = 26, KI = 27, KD = 28, DT = 29
};
/* CHECK: no check, checking, a contact held in the step just run, FOUND_TIME holds d->time after that step */
enum { OFF = 0, CHECKING = 1, PENDING = 2, FOUND = 3 };

typedef union {
  int64_t i;
  double f;
} word;

static word *table = NULL;

#ifndef IACO_DWA_NATIVE_KEY
#define IACO_DWA_NATIVE_KEY 0
#endif

/* The hash of this file the library was built from (sim/native_c.py: source_key). */
int64_t iaco_dwa_native_key(void) { return IACO_DWA_NATIVE_KEY; }

/* The MuJoCo version of the headers it was built with. */
int64_t iaco_dwa_native_mjversion(void) { return mjVERSION_HEADER; }

/* CAPACITY, WORDS and the word indices, for Python to compare with its own (n: room in out). */
int iaco_dwa_native_words(int64_t *out, int n) {
  const int64_t v[] = {CAPACITY, WORDS, DATA, ACTIVE, PID, CHECK, FOUND_TIME, CALLS, DOF, ACT, HAS_LAST, QVEL,
                       CTRL, KIND, NGEOM, TARGET, INTEGRAL, LAST, LO, HI, KP, KI, KD, DT, OFF, CHECKING,
                       PENDING, FOUND};
  int count = (int)(sizeof v / sizeof v[0]);
  for (int k = 0; k < count && k < n; k++) out[k] = v[k];
  return count;
}

/* offsetof(mjData, ncon), offsetof(mjData, time), offsetof(mjData, qvel), offsetof(mjData, ctrl),
 * offsetof(mjData, contact), sizeof(mjContact), offsetof(mjContact, geom): checked against the bindings. */
void iaco_dwa_native_offsets(int64_t out[7]) {
  out[0] = offsetof(mjData, ncon);
  out[1] = offsetof(mjData, time);
  out[2] = offsetof(mjData, qvel);
  out[3] = offsetof(mjData, ctrl);
  out[4] = offsetof(mjData, contact);
  out[5] = sizeof(mjContact);
  out[6] = offsetof(mjContact, geom);
}

/* The slot table (owned by Python, alive for the process). */
void iaco_dwa_native_init(word *slots) { table = slots; }

/* WheelPID.update on the slot `row`: the same operations in the same order. */
static void pid(word *row, mjData *d) {
  const double dt = row[DT].f, kp = row[KP].f, ki = row[KI].f, kd = row[KD].f;
  for (int k = 0; k < 2; k++) {
    double speed = d->qvel[row[DOF + k].i];
    double err = row[TARGET + k].f - speed;
    double rate = 0.0;
    if (row[HAS_LAST + k].i != 0) rate = (speed - row[LAST + k].f) / dt;
    row[LAST + k].f = speed;
    row[HAS_LAST + k].i = 1;
    double lo = row[LO + k].f, hi = row[HI + k].f;
    double integral = row[INTEGRAL + k].f;
    double candidate = integral + ki * err * dt;
    double raw = kp * err + candidate - kd * rate;
    double u = raw > hi ? hi : raw < lo ? lo : raw;
    if (raw == u || (err > 0.0) != (raw > u)) integral = candidate;
    row[INTEGRAL + k].f = integral > hi ? hi : integral < lo ? lo : integral;
    d->ctrl[row[ACT + k].i] = u;
  }
}

/* QBot.touching_obstacle on d's current contacts (geom kinds: 1 robot, 2 floor, 0 anything else; a negative
 * id counts from the end, as a Python index does). */
static int touching(const word *row, const mjData *d) {
  const int8_t *kind = (const int8_t *)(intptr_t)row[KIND].i;
  const int64_t ngeom = row[NGEOM].i;
  for (int i = 0; i < d->ncon; i++) {
    int64_t a = d->contact[i].geom[0], b = d->contact[i].geom[1];
    int ka = kind[a < 0 ? a + ngeom : a], kb = kind[b < 0 ? b + ngeom : b];
    if ((ka == 1 && kb == 0) || (kb == 1 && ka == 0)) return 1;
  }
  return 0;
}

/* mjcb_control: the PID and the contact check of the active slot of d (nothing for any other data). */
void iaco_dwa_native_control(const mjModel *m, mjData *d) {
  (void)m;
  if (table == NULL) return;
  word *row = NULL;
  for (int s = 0; s < CAPACITY; s++) {
    if (table[s * WORDS + DATA].i == (int64_t)(intptr_t)d) {
      row = table + s * WORDS;
      break;
    }
  }
  if (row == NULL || row[ACTIVE].i == 0) return;
  row[CALLS].i += 1;
  if (row[PID].i != 0) pid(row, d);
  int64_t check = row[CHECK].i;
  if (check == PENDING) { /* the contact held in the previous step: this step starts at d->time after it */
    row[FOUND_TIME].f = d->time;
    row[CHECK].i = FOUND;
  } else if (check == CHECKING && touching(row, d)) {
    row[CHECK].i = PENDING;
  }
}
