/* A careful hand-written C version of the same per-sample loop (high-pass attitude, regression
 * vertical speed, 4 PIDs with error saturation, integral band and clamp anti-windup fed by the
 * mixer, tilt compensation, priority mixing, motor map), for an instruction-count comparison
 * with `FlightController::step` (see the README).
 *
 * It does the work the Rust step must do on every sample in flight, so that the two loops
 * compare fairly: sample and set-point validation (range and finiteness), the Euler-rate
 * gimbal guard, a finiteness check of each filter result (the estimators' NonFiniteResult),
 * the set-point clamps (tilt limit, height range), the mode check (flying / landing with the
 * landing cut-off), the fix-age clock, the per-channel limit flags of the mixer, and the whole
 * output record (PWM counts, fractions, speeds, mode, estimates, limits, rejected counter, the
 * set points flown), and the fault handling of issue 20: the sonar's innovation gate with its
 * stand-in prediction and re-acquisition count, the height's staleness clocks, the stale-height
 * thrust hold and descent, the motor fault detector (attitude error with a limited mixer
 * channel) and its latch, and the fault bits of the output.
 * It still leaves out what only configurability costs in Rust: the run-time choice of
 * estimator, derivative mode, derivative low-pass, anti-windup strategy and mixing (here fixed
 * at compile time), the overflow-safe fallback of the PID, and the bounding of mixer demands.
 * It has the Rust step's economies too (a careful C programmer's): the sines and cosines of
 * the attitude computed once per sample (for this sample's tilt compensation and the next
 * one's Euler rates), clamps written in the compare order of the SSE min/max instructions, and
 * the mixer's pairwise yaw search only when roll, pitch and yaw do not fit as they are.
 *
 * The output record has two forms, motor by motor in one loop (the default) and, with
 * -DSPLIT_OUTPUT, step by step for all four motors in separate branch-free loops (as the Rust
 * step): which is faster depends on the compiler's target and level, so both are counted.
 *
 *   cc -O2 -std=c99 -Wall -Wextra -Wpedantic -o step benches/reference_step.c -lm && ./step
 *   valgrind --tool=callgrind --callgrind-out-file=/dev/null ./step 10000
 *   valgrind --tool=callgrind --callgrind-out-file=/dev/null ./step 20000
 *   (instructions per step = difference / 10000; ./step N prints its wall time per step.)
 *   ./step N records  (also prints 32 whole output records after the timed steps)
 * `benches/count_instructions.sh` counts this and the Rust step with gcc -O2, -O3 and -Os, on
 * x86-64 (callgrind) and ARMv7 Thumb-2 (qemu-arm, one instruction per translation block). */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

typedef struct { float kp, ki, kd, elim, ilim, band, omin, omax; int wrap; } pid_cfg;
typedef struct { float i, unl, ach; int init; } pid_st;

static float wrapf(float x) {
  const float PI = 3.14159265f, TAU = 6.2831853f;
  if (x > -PI && x <= PI) return x;
  x = fmodf(x, TAU);
  if (x > PI) x -= TAU;
  else if (x <= -PI) x += TAU;
  return x;
}
/* NaN-free inputs; this compare order compiles to maxss/minss (the branchy `x < lo ? lo : ...`
 * costs about 3 instructions more per clamp with gcc -O2). */
static float clampf(float x, float lo, float hi) { x = lo > x ? lo : x; return hi < x ? hi : x; }
/* Plain compares, as the Rust step's max_f/min_f (libm's fmaxf/fminf are calls that handle NaN,
 * which cannot occur here). */
static float maxf(float a, float b) { return a > b ? a : b; }
static float minf(float a, float b) { return a < b ? a : b; }

static float pid_update(const pid_cfg *c, pid_st *s, float sp, float m, float rate, float ff, float dt) {
  float e = sp - m; if (c->wrap) e = wrapf(e); e = clampf(e, -c->elim, c->elim);
  float p = c->kp * e, d = -c->kd * rate;
  float ii = s->i + (fabsf(e) <= c->band ? c->ki * e * dt : 0.0f);
  if (ii != s->i) {
    float tol = 1e-5f * maxf(maxf(fabsf(s->unl), fabsf(s->ach)), 1.0f);
    int up = s->init && s->ach < s->unl - tol, lo = s->init && s->ach > s->unl + tol;
    float base = p + d + ff;
    if ((ii > s->i && (up || base + ii > c->omax)) || (ii < s->i && (lo || base + ii < c->omin))) ii = s->i;
  }
  ii = clampf(ii, -c->ilim, c->ilim);
  float u = p + ii + d + ff;
  if (!isfinite(u)) return NAN;
  s->i = ii; s->unl = u; s->ach = clampf(u, c->omin, c->omax); s->init = 1;
  return s->ach;
}

typedef struct {
  pid_cfg cfg[4]; pid_st st[4];
  float hp_a, hp_b, tau, roll, pitch, g_prev[2]; int hp_init;
  float sphi, cphi, sth, cth; /* sines and cosines of roll and pitch, kept with them */
  float yaw, h, vz, hbuf[3]; int hn, hhead;
  float href, hover, tiltcos, wmin, wmax, cmin, cmax, smin, kcount;
  float motor[4];
  float tilt_sp, hmin, hmax, cutoff, fix_age; int mode, rejected; int lim[4];
  float ref[4]; /* the set points the loops flew: height, roll, pitch, yaw */
  /* Faults: the sonar gate, the height's clocks, the stale hold, the motor fault detector. */
  float h_gate, h_since, h_age, h_cand, h_timeout, stale_hold, descent_frac, descent_s;
  int h_run, h_reacquire;
  float mf_err, mf_s, mf_clock, mf_cutoff; int motor_fault, faults;
} ctl;

/* The output record of one step (FlightOutput). */
typedef struct {
  float frac[4]; unsigned short pwm[4]; float speed[4]; int mode;
  float roll, pitch, yaw, rate[3], h, vz, pos[4], fix_age; int lim[4]; int fix_rejected; int rejected;
  float ref[4]; int faults;
} output;

enum { MOTORS_OFF, TAKE_OFF, FLYING, LANDING };
enum { F_HEIGHT_REFUSED = 1, F_HEIGHT_STALE = 4, F_MOTOR = 16, F_DESCENDING = 32 };

/* -1 limited above, +1 below, 0 free (Limit::of). */
static int limit_of(float demanded, float achieved) {
  float tol = 1e-5f * maxf(maxf(fabsf(demanded), fabsf(achieved)), 1.0f);
  return achieved < demanded - tol ? -1 : (achieved > demanded + tol ? 1 : 0);
}

static const float RS[4] = {1, -1, -1, 1}, PS[4] = {-1, -1, 1, 1}, YS[4] = {1, -1, 1, -1};

static void mix(ctl *c, float t, float r, float p, float y, float out[4], float ach[4]) {
  float rp[4], yw[4], a[4], range = c->wmax - c->wmin;
  float mx = -1e30f, mn = 1e30f;
  for (int i = 0; i < 4; i++) { rp[i] = 0.70710678f * (RS[i] * r + PS[i] * p); yw[i] = YS[i] * y;
    mx = maxf(mx, rp[i]); mn = minf(mn, rp[i]); }
  if (mx - mn > range) { float k = range / (mx - mn); for (int i = 0; i < 4; i++) rp[i] *= k; }
  mx = -1e30f; mn = 1e30f;
  for (int i = 0; i < 4; i++) { a[i] = rp[i] + yw[i]; mx = maxf(mx, a[i]); mn = minf(mn, a[i]); }
  if (mx - mn > range) { /* yaw does not fit: the largest share of it that does */
    float sy = 1.0f;
    for (int i = 0; i < 4; i++) for (int j = 0; j < 4; j++) { float sl = yw[i] - yw[j], b = rp[i] - rp[j];
      if (sl > 0 && b + sl > range) sy = minf(sy, (range - b) / sl); }
    sy = clampf(sy, 0, 1); mx = -1e30f; mn = 1e30f;
    for (int i = 0; i < 4; i++) { a[i] = rp[i] + sy * yw[i]; mx = maxf(mx, a[i]); mn = minf(mn, a[i]); }
  }
  float lo = c->wmin - mn, hi = c->wmax - mx, tt = lo <= hi ? clampf(t, lo, hi) : 0.5f * (lo + hi);
  for (int i = 0; i < 4; i++) out[i] = clampf(tt + a[i], c->wmin, c->wmax);
  ach[0] = 0.25f * (out[0] + out[1] + out[2] + out[3]);
  ach[1] = 0.35355339f * (out[0] + out[3] - out[1] - out[2]);
  ach[2] = 0.35355339f * (out[2] + out[3] - out[0] - out[1]);
  ach[3] = 0.25f * (out[0] + out[2] - out[1] - out[3]);
}

static void fill_output(const ctl *c, const float g[3], output *o) {
#ifdef SPLIT_OUTPUT
  /* The map computed for all four motors, then the fractions and the counts, each loop
   * branch-free (a selection, not a branch), as the Rust step writes it: faster with gcc on
   * x86-64 (vectorised), slower at -O2 and -Os on ARM (benches/count_instructions.sh counts
   * both forms). */
  float cnt[4];
  for (int i = 0; i < 4; i++) {
    float w = c->motor[i], mapped = clampf(c->cmin + (w - c->smin) * c->kcount, c->cmin, c->cmax);
    cnt[i] = w > 0 ? mapped : 0.0f;
  }
  for (int i = 0; i < 4; i++) o->frac[i] = cnt[i] / 511.0f;
  for (int i = 0; i < 4; i++) o->pwm[i] = (unsigned short)(cnt[i] + 0.5f); /* in 0..511: rounds half up, as the Rust step */
  for (int i = 0; i < 4; i++) { o->speed[i] = c->motor[i]; o->lim[i] = c->lim[i]; }
#else
  /* Motor by motor, in one loop. */
  for (int i = 0; i < 4; i++) {
    float w = c->motor[i], cnt = w > 0 ? clampf(c->cmin + (w - c->smin) * c->kcount, c->cmin, c->cmax) : 0.0f;
    o->frac[i] = cnt / 511.0f; o->pwm[i] = (unsigned short)(cnt + 0.5f); /* in 0..511: rounds half up, as the Rust step */ o->speed[i] = w; o->lim[i] = c->lim[i];
  }
#endif
  o->mode = c->mode; o->roll = c->roll; o->pitch = c->pitch; o->yaw = c->yaw;
  for (int i = 0; i < 3; i++) o->rate[i] = g[i];
  o->h = c->h; o->vz = c->vz; for (int i = 0; i < 4; i++) o->pos[i] = 0.0f;
  o->fix_age = c->fix_age; o->fix_rejected = 0; o->rejected = c->rejected;
  for (int i = 0; i < 4; i++) o->ref[i] = c->ref[i];
  o->faults = c->faults;
}

/* Opaque to main (no inlining, cloning or other interprocedural use of main's constants):
 * the driver calls the step from another translation unit with samples and set points the
 * compiler cannot know, as the Rust driver `examples/step_count.rs` hides them behind
 * `black_box`. Inlined, gcc folds the harness's constant dt and set points into the step
 * (about 80 instructions fewer at -O2). */
__attribute__((noipa)) static int step(ctl *c, const float g[3], const float acc[3], float h, int newh, float dt,
                float sp_h, float sp_r, float sp_p, float sp_y, output *o) {
  if (!(dt >= 1e-4f && dt <= 0.1f)) { c->rejected++; return -1; }
  for (int i = 0; i < 3; i++) if (!(fabsf(g[i]) <= 100) || !(fabsf(acc[i]) <= 100)) { c->rejected++; return -1; }
  if (!(fabsf(h) <= 100) || !isfinite(sp_h + sp_r + sp_p + sp_y)) { c->rejected++; return -1; }
  float sphi = c->sphi, cphi = c->cphi, sth = c->sth, cth = c->cth;
  float rr = g[0], pr = g[1], yr = g[2];
  if (fabsf(cth) > 0.1f) { /* gimbal guard, as the Rust step */
    float tth = sth / cth;
    rr = g[0] + sphi * tth * g[1] + cphi * tth * g[2]; pr = cphi * g[1] - sphi * g[2];
    yr = (sphi * g[1] + cphi * g[2]) / cth; }
  (void)acc; /* the high-pass filter uses no accelerometer */
  float rates[2] = {rr, pr}, next[2], *ang[2] = {&c->roll, &c->pitch};
  for (int k = 0; k < 2; k++) { float gp = c->hp_init ? c->g_prev[k] : rates[k];
    next[k] = c->hp_a * *ang[k] + c->tau * c->hp_b * (rates[k] + gp);
    if (!isfinite(next[k])) { c->rejected++; return -1; } }
  for (int k = 0; k < 2; k++) { *ang[k] = next[k]; c->g_prev[k] = rates[k]; }
  c->hp_init = 1;
  /* Once per sample: this sample's tilt compensation and the next one's Euler rates. */
  c->sphi = sinf(c->roll); c->cphi = cosf(c->roll); c->sth = sinf(c->pitch); c->cth = cosf(c->pitch);
  c->yaw = wrapf(c->yaw + yr * dt);
  c->fix_age += dt;
  c->h_since += dt; c->h_age += dt;
  int refused = 0;
  if (newh) {
    /* The innovation gate against the prediction; a refused reading's place is taken by the
     * prediction, and enough consistent refusals restart the window on the reading. */
    float pred = c->h + c->vz * c->h_since, use = h;
    if (c->hn > 0 && !(fabsf(h - pred) <= c->h_gate)) {
      c->h_run = c->h_run > 0 && fabsf(h - c->h_cand) <= c->h_gate ? c->h_run + 1 : 1;
      if (c->h_run >= c->h_reacquire) { c->hn = 0; c->h_run = 0; c->vz = 0.0f; } else { use = pred; refused = 1; }
    } else c->h_run = 0;
    c->h_cand = h;
    c->hbuf[c->hhead] = use; c->hhead = (c->hhead + 1) % 3; if (c->hn < 3) c->hn++;
    if (c->hn == 3) { float y0 = c->hbuf[c->hhead], y2 = c->hbuf[(c->hhead + 2) % 3]; c->vz = (y2 - y0) / 2.0f / 0.04f; }
    c->h = use; c->h_since = 0.0f; if (!refused) c->h_age = 0.0f; }
  c->rejected = 0;
  /* Mode: flying while the height set point is positive, else landing down to the cut-off. */
  float target = clampf(sp_h, c->hmin, c->hmax);
  if (sp_h > 0) { c->mode = FLYING; } else { c->mode = LANDING; target = 0.0f; }
  /* Faults first: a stale height holds the hover thrust, then descends; a motor fault lands. */
  float h_over = c->h_age - c->h_timeout;
  c->faults = (h_over > 0 ? F_HEIGHT_STALE : 0) | (c->motor_fault ? F_MOTOR : 0);
  int stop = 0;
  if (c->motor_fault || h_over > c->stale_hold) {
    c->faults |= F_DESCENDING; c->mode = LANDING; target = 0.0f;
    stop = (c->motor_fault && c->h < c->mf_cutoff) || h_over > c->stale_hold + c->descent_s; }
  float d = clampf(target - c->href, -0.3f * dt, 0.5f * dt); c->href += d;
  if (stop || (c->mode == LANDING && c->h < c->cutoff)) {
    c->mode = MOTORS_OFF; c->faults = c->motor_fault ? F_MOTOR : 0;
    for (int i = 0; i < 4; i++) { c->motor[i] = 0.0f; c->ref[i] = 0.0f; }
    fill_output(c, g, o); return 0; }
  int degraded = c->motor_fault || h_over > 0;
  if (degraded && c->motor_fault) sp_y = c->yaw;
  if (degraded && h_over > 0) c->href = c->h;
  sp_r = clampf(sp_r, -c->tilt_sp, c->tilt_sp); sp_p = clampf(sp_p, -c->tilt_sp, c->tilt_sp);
  c->ref[0] = c->href; c->ref[1] = sp_r; c->ref[2] = sp_p; c->ref[3] = sp_y;
  float u[4];
  u[0] = pid_update(&c->cfg[0], &c->st[0], c->href, c->h, c->vz, c->hover, dt);
  u[1] = pid_update(&c->cfg[1], &c->st[1], sp_r, c->roll, g[0], 0, dt);
  u[2] = pid_update(&c->cfg[2], &c->st[2], sp_p, c->pitch, g[1], 0, dt);
  u[3] = pid_update(&c->cfg[3], &c->st[3], sp_y, c->yaw, g[2], 0, dt);
  float vs = maxf(c->cphi * c->cth, c->tiltcos), k = 1.0f / sqrtf(vs);
  float ach[4];
  float dem[4] = {u[0] * k, u[1], u[2], u[3]};
  if (degraded && h_over > 0) dem[0] = c->hover * (h_over > c->stale_hold ? sqrtf(c->descent_frac) : 1.0f) * k;
  mix(c, dem[0], dem[1], dem[2], dem[3], c->motor, ach);
  for (int i = 0; i < 4; i++) c->lim[i] = limit_of(dem[i], ach[i]);
  c->st[0].ach = ach[0] / k; c->st[1].ach = ach[1]; c->st[2].ach = ach[2]; c->st[3].ach = ach[3];
  /* The motor fault detector: the attitude error first, the limits only when it is large. */
  float err = maxf(fabsf(c->ref[1] - c->roll), fabsf(c->ref[2] - c->pitch));
  if (err > c->mf_err && (c->lim[1] || c->lim[2] || c->lim[3])) {
    c->mf_clock += dt; if (c->mf_clock > c->mf_s) c->motor_fault = 1;
  } else c->mf_clock = 0.0f;
  c->faults |= refused ? F_HEIGHT_REFUSED : 0;
  fill_output(c, g, o);
  return 0;
}

int main(int argc, char **argv) {
  int n = argc > 1 ? atoi(argv[1]) : 100000;
  ctl c = {0};
  float W = 3054.4f;
  pid_cfg h = {1401, 420, 841, 1.0f, 916, 0.05f, 1566.6f, 4261, 0};
  pid_cfg r = {1062, 1274, 142, 0.6f, 270, 0.03f, -1347, 1347, 1};
  pid_cfg y = {767, 307, 345, 0.6f, 270, 0.05f, -1347, 1347, 1};
  c.cfg[0] = h; c.cfg[1] = r; c.cfg[2] = r; c.cfg[3] = y;
  c.tau = 2.0f; c.hp_a = (4.0f - 0.005f) / (4.0f + 0.005f); c.hp_b = 0.005f / (4.0f + 0.005f);
  c.cphi = 1.0f; c.cth = 1.0f;
  c.href = 1.0f; c.h = 1.0f; c.hover = W; c.tiltcos = cosf(0.6f); c.wmin = 1566.6f; c.wmax = 4261;
  c.cmin = 56; c.cmax = 511; c.smin = 1416.5f; c.kcount = 455.0f / (4261.0f - 1416.5f);
  c.tilt_sp = 0.20943951f; c.hmin = 0.4f; c.hmax = 6.0f; c.cutoff = 0.3f; c.mode = FLYING;
  c.h_gate = 0.3f; c.h_reacquire = 5; c.h_timeout = 0.5f; c.stale_hold = 2.0f; c.descent_frac = 0.9f;
  c.descent_s = 3.0f; c.mf_err = 0.35f; c.mf_s = 0.25f; c.mf_cutoff = 1.0f;
  float gs[64][3];
  for (int k = 0; k < 64; k++) { float t = k * 0.005f; gs[k][0] = 0.01f * sinf(3 * t); gs[k][1] = -0.02f * cosf(2 * t); gs[k][2] = 0.003f; }
  float acc[3] = {0.01f, -0.005f, 1.0f};
  output out; unsigned s = 0;
  struct timespec a, b; clock_gettime(CLOCK_MONOTONIC, &a);
  for (int k = 0; k < n; k++) { if (step(&c, gs[k % 64], acc, 1.0f, k % 8 == 0, 0.005f, 1.0f, 0, 0, 0, &out) == 0) s += out.pwm[0]; }
  clock_gettime(CLOCK_MONOTONIC, &b);
  fprintf(stderr, "%.1f ns/step\n", ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / n);
  printf("%u\n", s);
  if (argc > 2) {
    /* ./step N records: after the N timed steps, the output records of 16 more in flight and
     * of 16 landing below the cut-off (motors off once the sonar's gate has taken the jump to
     * 0.1 m as a real step, at the 5th reading), one line each (CI compares the two forms of
     * the output record with this). */
    for (int k = 0; k < 32; k++) {
      int landing = k >= 16;
      if (step(&c, gs[k % 64], acc, landing ? 0.1f : 1.0f, 1, 0.005f, landing ? 0.0f : 1.0f, 0, 0, 0, &out) != 0) return 1;
      printf("%d", out.mode);
      for (int i = 0; i < 4; i++) printf(" %u %a %a %d", out.pwm[i], out.frac[i], out.speed[i], out.lim[i]);
      printf("\n");
    }
  }
  return 0;
}
