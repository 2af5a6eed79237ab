// The Coulomb slide model's stepping loop in C (twowheel_mj/physics/slide_native.py loads it).
//
// `SingleEngine.step` of one simulation under `SlideFriction`, operation for operation: while a
// wheel slides, each physics step is taken alone, with the wheel's Coulomb force set in
// xfrc_applied and its servo command held within reach of its spin before it, and the slide
// update (grip / slide switches, the wheels' condim) after it; while both grip, the rest of the
// call is one stretch of steps and one update at its end. Every quantity is computed with the
// same IEEE operations in the same order as the Python floats of `SlideFriction`
// (`_contact_slip_one`, `_update_rows`, `forces`, `servo_ctrl`), and the file is compiled with
// -ffp-contract=off, so the trajectories are those of the Python loop bit for bit
// (tests/test_slide_native.py).
//
// An mju_error inside mj_step is caught per thread as MuJoCo's Python bindings catch it (a
// thread-local log handler that jumps back here) and returned as a message, not a crash.

#include <math.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <mujoco/mujoco.h>

// Exported by libmujoco: the per-thread log handler the Python bindings use to catch mju_error,
// and the process's own handler.
mjfLogHandler _mjPRIVATE_setTlsLogHandler(mjfLogHandler handler);
mjfLogHandler _mjPRIVATE_getGlobalLogHandler(void);

typedef struct {  // one vehicle structure's constants (SlideFriction's attributes)
  int root_qpos, root_qvel;
  int spin_qvel[2], contact[2], bodies[2], geoms[2], motors[2], grip_condim[2];
  double offset[2][3], axis[2][3];
  double floor_z;
  double slide_speed, lone_slide_speed, grip_speed, cone_share;  // cone_share: 1 - ON_CONE
  int grip_checks;
} tw_slide;

typedef struct {  // one simulation's slide state: pointers into SlideFriction's arrays
  uint8_t* sliding;   // [2]
  int64_t* calm;      // [2]
  double* last_slip;  // [2][2]
  double mu, kv[2], torque[2];
  int enabled;
} tw_sim;

typedef struct {  // the switches of one call: (physics step, simulation, wheel, state) each
  int64_t* rows;  // [cap][4]
  int count, cap;
} tw_events;

static _Thread_local jmp_buf error_jump;
static _Thread_local char error_text[512];
static _Thread_local mjfLogHandler forward_to;  // where warnings and the rest go on to

static void on_log(const mjLogMessage* msg) {
  if (msg->level != mjLOG_ERROR) {
    if (forward_to) {  // MuJoCo's console line and log file, or the caller's own handler
      forward_to(msg);
    }
    return;
  }
  if (msg->func) {
    snprintf(error_text, sizeof(error_text), "%s: %s", msg->func, msg->subject);
  } else {
    snprintf(error_text, sizeof(error_text), "%s", msg->subject);
  }
  longjmp(error_jump, 1);
}

// `_contact_slip_one`: each wheel's contact-point slip velocity (world x, y) and centre height.
static void contact_slip(const tw_slide* c, const mjtNum* qpos, const mjtNum* qvel,
                         double sx[2], double sy[2], double height[2]) {
  int r = c->root_qpos;
  double w = qpos[r + 3], x = qpos[r + 4], y = qpos[r + 5], z = qpos[r + 6];
  double rot[3][3] = {
    {1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
    {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
    {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)},
  };
  int v = c->root_qvel;
  double lin_x = qvel[v], lin_y = qvel[v + 1];
  double om[3];
  for (int i = 0; i < 3; i++) {
    om[i] = rot[i][0] * qvel[v + 3] + rot[i][1] * qvel[v + 4] + rot[i][2] * qvel[v + 5];
  }
  double centre_z = qpos[r + 2];
  for (int k = 0; k < 2; k++) {
    double o[3], a[3];
    for (int i = 0; i < 3; i++) {
      const double* off = c->offset[k];
      const double* ax = c->axis[k];
      o[i] = rot[i][0] * off[0] + rot[i][1] * off[1] + rot[i][2] * off[2];
      a[i] = rot[i][0] * ax[0] + rot[i][1] * ax[1] + rot[i][2] * ax[2];
    }
    double spin = qvel[c->spin_qvel[k]];
    double h = centre_z + o[2] - c->floor_z;
    double vx = lin_x + om[1] * o[2] - om[2] * o[1];
    double vy = lin_y + om[2] * o[0] - om[0] * o[2];
    double big_x = om[0] + spin * a[0];
    double big_y = om[1] + spin * a[1];
    sx[k] = vx - h * big_y;
    sy[k] = vy + h * big_x;
    height[k] = h;
  }
}

// `_update_rows` of one simulation: switch its wheels between gripping and sliding; the number
// of wheels switched (their condim edited in the model).
static int update(const tw_slide* c, mjModel* m, const mjData* d, const tw_sim* s, int sim,
                  int64_t step, tw_events* events) {
  if (!s->enabled) {
    return 0;
  }
  const mjtNum* sens = d->sensordata;
  double share = c->cone_share * s->mu;
  int cone[2], air[2], busy[2], sliding[2];
  for (int k = 0; k < 2; k++) {
    double n = sens[c->contact[k]], t1 = sens[c->contact[k] + 1], t2 = sens[c->contact[k] + 2];
    double limit = share * n;
    cone[k] = t1 * t1 + t2 * t2 >= limit * limit;
    air[k] = n <= 0.0;
    sliding[k] = s->sliding[k] != 0;
    busy[k] = cone[k] || air[k] || sliding[k];
  }
  if (!(busy[0] || busy[1])) {
    return 0;  // every wheel grips with room: nothing to judge
  }
  double sx[2], sy[2], height[2];
  contact_slip(c, d->qpos, d->qvel, sx, sy, height);
  int switched[2];
  for (int k = 0; k < 2; k++) {
    double speed = sqrt(sx[k] * sx[k] + sy[k] * sy[k]);
    int start = !sliding[k] && (cone[k] || air[k]) && speed > c->slide_speed &&
                (busy[1 - k] || speed > c->lone_slide_speed);
    s->calm[k] = sliding[k] && speed < c->grip_speed ? s->calm[k] + 1 : 0;
    double* last = s->last_slip + 2 * k;
    int turned = sx[k] * last[0] + sy[k] * last[1] < 0.0;
    last[0] = sx[k];
    last[1] = sy[k];
    int stop = sliding[k] && (s->calm[k] >= c->grip_checks || turned);
    switched[k] = start || stop;
  }
  int count = 0;
  for (int k = 0; k < 2; k++) {
    if (!switched[k]) {
      continue;
    }
    int state = !sliding[k];
    s->sliding[k] = (uint8_t)state;
    s->calm[k] = 0;
    m->geom_condim[c->geoms[k]] = state ? 1 : c->grip_condim[k];
    if (events->count < events->cap) {
      int64_t* row = events->rows + 4 * events->count;
      row[0] = step;
      row[1] = sim;
      row[2] = k;
      row[3] = state;
    }
    events->count++;
    count++;
  }
  return count;
}

// `forces` and `servo_ctrl` of one simulation: Coulomb friction on each sliding wheel into
// xfrc_applied, and each sliding wheel's servo command held within torque / kv of its spin.
static void sliding_inputs(const tw_slide* c, mjData* d, const tw_sim* s,
                           const double command[2]) {
  double sx[2], sy[2], height[2];
  contact_slip(c, d->qpos, d->qvel, sx, sy, height);
  for (int k = 0; k < 2; k++) {
    double speed = sqrt(sx[k] * sx[k] + sy[k] * sy[k]);
    double raw = d->sensordata[c->contact[k]];
    double normal = raw > 0.0 || isnan(raw) ? raw : 0.0;  // np.maximum(raw, 0.0)
    double scale = s->sliding[k] && speed > 0.0 ? s->mu * normal : 0.0;
    scale = scale / (speed > 0.0 ? speed : 1.0);
    double fx = -scale * sx[k], fy = -scale * sy[k];
    mjtNum* row = d->xfrc_applied + 6 * c->bodies[k];
    row[0] = fx;
    row[1] = fy;
    row[2] = 0.0;
    row[3] = height[k] * fy;
    row[4] = -height[k] * fx;
    row[5] = 0.0;
    double held = command[k];
    if (s->sliding[k]) {  // np.clip(command, spin - reach, spin + reach)
      double spin = d->qvel[c->spin_qvel[k]];
      double reach = s->torque[k] / s->kv[k];
      double low = spin - reach, high = spin + reach;
      if (held < low) {
        held = low;
      }
      if (held > high) {
        held = high;
      }
    }
    d->ctrl[c->motors[k]] = held;
  }
}

// `SingleEngine.step` (its sliding branch) of one simulation: nstep physics steps after
// steps_run; 0, or -1 when MuJoCo raised (error_text says why).
static int step_one(const tw_slide* c, mjModel* m, mjData* d, const tw_sim* s, int sim,
                    int nstep, int64_t steps_run, tw_events* events) {
  double command[2] = {d->ctrl[c->motors[0]], d->ctrl[c->motors[1]]};
  mjfLogHandler previous = _mjPRIVATE_setTlsLogHandler(on_log);
  forward_to = previous ? previous : _mjPRIVATE_getGlobalLogHandler();
  if (setjmp(error_jump)) {
    _mjPRIVATE_setTlsLogHandler(previous);
    d->ctrl[c->motors[0]] = command[0];
    d->ctrl[c->motors[1]] = command[1];
    return -1;
  }
  while (nstep > 0) {
    int n = nstep;
    if (s->sliding[0] || s->sliding[1]) {
      sliding_inputs(c, d, s, command);
      n = 1;
    } else {
      d->ctrl[c->motors[0]] = command[0];
      d->ctrl[c->motors[1]] = command[1];
    }
    for (int i = 0; i < n; i++) {
      mj_step(m, d);
    }
    steps_run += n;
    nstep -= n;
    if (update(c, m, d, s, sim, steps_run, events) && !(s->sliding[0] || s->sliding[1])) {
      memset(d->xfrc_applied + 6 * c->bodies[0], 0, 6 * sizeof(mjtNum));
      memset(d->xfrc_applied + 6 * c->bodies[1], 0, 6 * sizeof(mjtNum));
    }
  }
  _mjPRIVATE_setTlsLogHandler(previous);
  d->ctrl[c->motors[0]] = command[0];
  d->ctrl[c->motors[1]] = command[1];
  return 0;
}

// Stretches of steps of one simulation on ``d``: stretch j runs from the end of stretch j - 1
// (``first`` for j = 0) to ``stretch_end[j]`` with servo command ``ctrl[j]`` (rad/s) sent at
// its start, in one `step_one` call (a chunk of an open-loop schedule, as its stepped loop takes
// it: a stepping call to each sample step and piece end; or one stretch, `BatchEngine.step`);
// after stretch j, with record_row[j] >= 0, the sensors go to row record_row[j] of ``out``
// (nsensordata each). Returns 0; or 2 when MuJoCo raised (error_text says why), 1 when with
// ``stop_on_warning`` it counted a warning: then the slide state, condim and the switches of
// the call are as they were before it (``d`` is the caller's to restore).
static int run_stretches(const tw_slide* c, mjModel* m, mjData* d, tw_sim* s, int sim,
                         int nstretch, const int64_t* stretch_end, const double* ctrl,
                         const int* record_row, mjtNum* out, int64_t first,
                         int stop_on_warning, tw_events* list) {
  int nsens = m->nsensordata;
  uint8_t sliding[2] = {s->sliding[0], s->sliding[1]};
  int64_t calm[2] = {s->calm[0], s->calm[1]};
  double last[4];
  memcpy(last, s->last_slip, sizeof(last));
  int warned[mjNWARNING];
  for (int w = 0; w < mjNWARNING; w++) {
    warned[w] = d->warning[w].number;
  }
  int before = list->count;
  int64_t step = first;
  int status = 0;
  for (int j = 0; j < nstretch && !status; j++) {
    d->ctrl[c->motors[0]] = ctrl[2 * j];
    d->ctrl[c->motors[1]] = ctrl[2 * j + 1];
    if (step_one(c, m, d, s, sim, (int)(stretch_end[j] - step), step, list)) {
      status = 2;
      break;
    }
    step = stretch_end[j];
    for (int w = 0; w < mjNWARNING && stop_on_warning; w++) {
      if (d->warning[w].number > warned[w]) {
        status = 1;
      }
    }
    if (record_row[j] >= 0) {
      memcpy(out + (size_t)record_row[j] * nsens, d->sensordata, nsens * sizeof(mjtNum));
    }
  }
  if (status) {  // as before the call, for the stepped way
    memcpy(s->sliding, sliding, sizeof(sliding));
    memcpy(s->calm, calm, sizeof(calm));
    memcpy(s->last_slip, last, sizeof(last));
    for (int k = 0; k < 2; k++) {
      m->geom_condim[c->geoms[k]] = sliding[k] ? 1 : c->grip_condim[k];
    }
    list->count = before;
  }
  return status;
}

// `run_stretches` of a single run on its own MjData (twowheel_mj/physics/rolled.py); its
// message in ``error`` when MuJoCo raised.
int tw_run(const tw_slide* c, mjModel* m, mjData* d, tw_sim* s, int nstretch,
           const int64_t* stretch_end, const double* ctrl, const int* record_row, mjtNum* out,
           int64_t first, int stop_on_warning, int64_t* events, int cap, int* nevents,
           char* error, int error_size) {
  tw_events list = {events, 0, cap};
  int status = run_stretches(c, m, d, s, 0, nstretch, stretch_end, ctrl, record_row, out, first,
                             stop_on_warning, &list);
  *nevents = list.count;
  if (status == 2) {
    snprintf(error, error_size, "%s", error_text);
  }
  return status;
}

// `run_stretches` of the simulations ``sims`` of a batch, each loaded in turn into one scratch
// MjData from its batch rows (``states``: nsim x nstate, mjSTATE_INTEGRATION; ``sensordata``:
// nsim x nsensordata; ``warnings``: nsim x mjNWARNING x 2), stepped, and written back, as
// mujoco.batch steps a simulation of a batch that is not persistent: simulation i with the
// commands stretch_ctrl[i] (nstretch x 2), its records in out_rows[i] (nrecord x nsensordata).
// One that stops keeps its batch rows as they were before the call, and status[i] says why
// (1 warned, 2 raised, its message in errors[i]; 0 ran).
//
// Several threads may run one call's simulations, each with its own scratch ``d`` and
// ``events``: each takes the next simulation not yet taken from the shared counter ``next``
// (so a thread that drew cheap runs takes more of them), and writes only that simulation's
// rows.
int tw_chunk(const tw_slide* c, mjModel** models, mjData* d, int* next, int count, const int* sims,
             tw_sim* rows, mjtNum* states, int nstate, mjtNum* sensordata, int32_t* warnings,
             int nstretch, const int64_t* stretch_end, const double* stretch_ctrl,
             const int* record_row, int nrecord, mjtNum* out_rows, int64_t first,
             int stop_on_warning, int64_t* events, int cap, int* nevents, int* status,
             char* errors, int error_size) {
  tw_events list = {events, 0, cap};
  int spec = mjSTATE_INTEGRATION;
  int nsens = models[0]->nsensordata;
  int stopped = 0;
  for (;;) {
    int i = __atomic_fetch_add(next, 1, __ATOMIC_RELAXED);
    if (i >= count) {
      break;
    }
    int sim = sims[i];
    mjModel* m = models[i];
    mjtNum* state = states + (size_t)sim * nstate;
    mjtNum* sens = sensordata + (size_t)sim * nsens;
    int32_t* warn = warnings + (size_t)sim * mjNWARNING * 2;
    mj_setState(m, d, state, spec);
    memcpy(d->sensordata, sens, nsens * sizeof(mjtNum));
    for (int w = 0; w < mjNWARNING; w++) {
      d->warning[w].lastinfo = warn[2 * w];
      d->warning[w].number = warn[2 * w + 1];
    }
    status[i] = run_stretches(c, m, d, &rows[i], sim, nstretch, stretch_end,
                              stretch_ctrl + (size_t)i * nstretch * 2, record_row,
                              out_rows + (size_t)i * nrecord * nsens, first, stop_on_warning,
                              &list);
    if (status[i]) {  // its batch rows left as they were
      if (status[i] == 2) {
        snprintf(errors + (size_t)i * error_size, error_size, "%s", error_text);
        mj_resetData(m, d);  // the scratch data, left mid-step by the error
      }
      stopped++;
      continue;
    }
    mj_getState(m, d, state, spec);
    memcpy(sens, d->sensordata, nsens * sizeof(mjtNum));
    for (int w = 0; w < mjNWARNING; w++) {
      warn[2 * w] = d->warning[w].lastinfo;
      warn[2 * w + 1] = d->warning[w].number;
    }
  }
  *nevents = list.count;
  return stopped;
}

typedef struct {  // one control period of a stepper: its inputs and outputs, kept between calls
  const tw_slide* c;
  mjModel* m;
  mjData* d;
  tw_sim* s;
  int nstep;              // in: physics steps of the period
  int64_t steps_run;      // in: physics steps before it
  mjtNum* row;            // in: where the period's sample goes (nsensordata)
  int pick[18];           // the sensors an observation reads, in `Stepper._state`'s order
  int quat_x, quat_y;     // the fault check's quaternion x, y (`LiftCheck.fine`)
  int lift[2];            // the wheel centres' heights
  double rest[2];         // their rest heights (m)
  double max_lift;        // most wheel lift (m); negative: no lift check
  double min_upright;     // the flip check's bound
  double two_pi;
  double heading;         // in: the last observation's heading; out: this one's (rad)
  double command[2];      // in: the command held (m/s), the observation's last two numbers
  double ctrl[2];         // in: the wheel speeds it commands (rad/s)
  int feedforward;        // 1: the servo command through the feedforward (`ServoFeedforward`)
  double ff_r, ff_length, ff_md, ff_gain;  // its constants: r, L, m d, r / kv
  double state[16];       // out: the observation's numbers, when fine
  int64_t* events;        // out: the slide switches, (step, 0, wheel, state) each
  int cap, nevents;
  int fine;               // out: 1 no warning, upright, wheels down (state written); 0 not
  char error[512];        // out: MuJoCo's message, when the call returns -1
} tw_period;

// `Loop.hold`'s fast path and `Stepper._state` of one period: `step_one` of nstep steps, the
// sample copied to ``row``, the fault check of `SingleEngine.fine`, and, when fine, the
// observation's 16 numbers (the heading followed from the last one); 0, or -1 when MuJoCo raised.
int tw_period_run(tw_period* p) {
  tw_events list = {p->events, 0, p->cap};
  mjData* d = p->d;
  double left = p->ctrl[0], right = p->ctrl[1];
  if (p->feedforward) {  // `ServoFeedforward._servo` without a rate, operation for operation
    double r = p->ff_r, length = p->ff_length;
    double speed = 0.5 * r * (left + right);
    double rate = r * (right - left) / (2.0 * length);
    double half = 0.5 * p->ff_md * p->ff_gain;
    double common = half * rate * rate, differential = half * speed * rate / length;
    left = left + common + differential + 0.0;
    right = right + common - differential + 0.0;
  }
  d->ctrl[p->c->motors[0]] = left;
  d->ctrl[p->c->motors[1]] = right;
  int status = step_one(p->c, p->m, d, p->s, 0, p->nstep, p->steps_run, &list);
  p->nevents = list.count;
  if (status) {
    snprintf(p->error, sizeof(p->error), "%s", error_text);
    return -1;
  }
  const mjtNum* v = d->sensordata;
  memcpy(p->row, v, p->m->nsensordata * sizeof(mjtNum));
  int fine = 1;
  for (int w = 0; w < mjNWARNING; w++) {
    if (d->warning[w].number != 0) {
      fine = 0;
    }
  }
  double qx = v[p->quat_x], qy = v[p->quat_y];
  if (!(1.0 - 2.0 * (qx * qx + qy * qy) >= p->min_upright)) {
    fine = 0;
  } else if (p->max_lift >= 0.0 && !(v[p->lift[0]] - p->rest[0] <= p->max_lift &&
                                     v[p->lift[1]] - p->rest[1] <= p->max_lift)) {
    fine = 0;
  }
  p->fine = fine;
  if (!fine) {
    return 0;  // the Python side checks, raises and reads the rest
  }
  double r[18];
  for (int k = 0; k < 18; k++) {
    r[k] = v[p->pick[k]];
  }
  // r: x y, quaternion w x y z, linear velocity x y, yaw rate, wheel angles L R, wheel speeds
  // L R, normal forces L R caster, wheel centre heights L R (`Stepper._pick`).
  double yaw = atan2(2.0 * (r[2] * r[5] + r[3] * r[4]), 1.0 - 2.0 * (r[4] * r[4] + r[5] * r[5]));
  double heading = yaw + p->two_pi * nearbyint((p->heading - yaw) / p->two_pi);
  p->heading = heading;
  double* out = p->state;
  out[0] = r[0];
  out[1] = r[1];
  out[2] = heading;
  out[3] = r[6] * cos(heading) + r[7] * sin(heading);
  for (int k = 0; k < 8; k++) {
    out[4 + k] = r[8 + k];  // yaw rate, angles, speeds, normal forces
  }
  out[12] = r[16] - p->rest[0];
  out[13] = r[17] - p->rest[1];
  out[14] = p->command[0];
  out[15] = p->command[1];
  return 0;
}
