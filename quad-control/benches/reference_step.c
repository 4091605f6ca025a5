/* A careful hand-written C version of the same per-sample loop (high-pass attitude, regression
 * vertical speed, 4 PIDs with error saturation, integral band and clamp anti-windup fed by the
 * mixer, tilt compensation, priority mixing, motor map), for an instruction-count comparison
 * with `FlightController::step` (see the README). It returns only the four PWM counts: no
 * estimates, no mode machine, no overflow fallback, no atomic rejection.
 *
 *   cc -O2 -std=c99 -Wall -Wextra -Wpedantic -o step benches/reference_step.c -lm && ./step
 *   valgrind --tool=callgrind ./step 10000; valgrind --tool=callgrind ./step 20000
 *   (instructions per step = difference / 10000) */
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
static float clampf(float x, float lo, float hi) { return x < lo ? lo : (x > hi ? hi : x); }

static float pid_update(const pid_cfg *c, pid_st *s, float sp, float m, float rate, float ff, float dt) {
  float e = sp - m; if (c->wrap) e = wrapf(e); e = clampf(e, -c->elim, c->elim);
  float p = c->kp * e, d = -c->kd * rate;
  float ii = s->i + (fabsf(e) <= c->band ? c->ki * e * dt : 0.0f);
  if (ii != s->i) {
    float tol = 1e-5f * fmaxf(fmaxf(fabsf(s->unl), fabsf(s->ach)), 1.0f);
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
  float yaw, h, vz, hbuf[3]; int hn, hhead;
  float href, hover, tiltcos, wmin, wmax, cmin, cmax, smin, kcount;
  float motor[4];
} ctl;

static const float RS[4] = {1, -1, -1, 1}, PS[4] = {-1, -1, 1, 1}, YS[4] = {1, -1, 1, -1};

static void mix(ctl *c, float t, float r, float p, float y, float out[4], float ach[4]) {
  float rp[4], yw[4], a[4], range = c->wmax - c->wmin;
  float mx = -1e30f, mn = 1e30f;
  for (int i = 0; i < 4; i++) { rp[i] = 0.70710678f * (RS[i] * r + PS[i] * p); yw[i] = YS[i] * y;
    mx = fmaxf(mx, rp[i]); mn = fminf(mn, rp[i]); }
  if (mx - mn > range) { float k = range / (mx - mn); for (int i = 0; i < 4; i++) rp[i] *= k; }
  float sy = 1.0f;
  for (int i = 0; i < 4; i++) for (int j = 0; j < 4; j++) { float sl = yw[i] - yw[j], b = rp[i] - rp[j];
    if (sl > 0 && b + sl > range) sy = fminf(sy, (range - b) / sl); }
  sy = clampf(sy, 0, 1); mx = -1e30f; mn = 1e30f;
  for (int i = 0; i < 4; i++) { a[i] = rp[i] + sy * yw[i]; mx = fmaxf(mx, a[i]); mn = fminf(mn, a[i]); }
  float lo = c->wmin - mn, hi = c->wmax - mx, tt = lo <= hi ? clampf(t, lo, hi) : 0.5f * (lo + hi);
  for (int i = 0; i < 4; i++) out[i] = clampf(tt + a[i], c->wmin, c->wmax);
  ach[0] = 0.25f * (out[0] + out[1] + out[2] + out[3]);
  ach[1] = 0.35355339f * (out[0] + out[3] - out[1] - out[2]);
  ach[2] = 0.35355339f * (out[2] + out[3] - out[0] - out[1]);
  ach[3] = 0.25f * (out[0] + out[2] - out[1] - out[3]);
}

static int step(ctl *c, const float g[3], const float acc[3], float h, int newh, float dt,
                float sp_h, float sp_r, float sp_p, float sp_y, unsigned short pwm[4]) {
  if (!(dt >= 1e-4f && dt <= 0.1f)) return -1;
  for (int i = 0; i < 3; i++) if (!isfinite(g[i]) || !isfinite(acc[i]) || fabsf(g[i]) > 100 || fabsf(acc[i]) > 100) return -1;
  if (!isfinite(h) || fabsf(h) > 100 || !isfinite(sp_h + sp_r + sp_p + sp_y)) return -1;
  float sphi = sinf(c->roll), cphi = cosf(c->roll), cth = cosf(c->pitch), tth = tanf(c->pitch);
  float rr = g[0] + sphi * tth * g[1] + cphi * tth * g[2], pr = cphi * g[1] - sphi * g[2];
  float yr = (sphi * g[1] + cphi * g[2]) / cth;
  (void)acc; /* the high-pass filter uses no accelerometer */
  float rates[2] = {rr, pr}, *ang[2] = {&c->roll, &c->pitch};
  for (int k = 0; k < 2; k++) { float gp = c->hp_init ? c->g_prev[k] : rates[k];
    *ang[k] = c->hp_a * *ang[k] + c->tau * c->hp_b * (rates[k] + gp); c->g_prev[k] = rates[k]; }
  c->hp_init = 1;
  c->yaw = wrapf(c->yaw + yr * dt);
  if (newh) { c->hbuf[c->hhead] = h; c->hhead = (c->hhead + 1) % 3; if (c->hn < 3) c->hn++;
    if (c->hn == 3) { float y0 = c->hbuf[c->hhead], y2 = c->hbuf[(c->hhead + 2) % 3]; c->vz = (y2 - y0) / 2.0f / 0.04f; }
    c->h = h; }
  float d = clampf(sp_h - c->href, -0.3f * dt, 0.5f * dt); c->href += d;
  float u[4];
  u[0] = pid_update(&c->cfg[0], &c->st[0], c->href, c->h, c->vz, c->hover, dt);
  u[1] = pid_update(&c->cfg[1], &c->st[1], sp_r, c->roll, g[0], 0, dt);
  u[2] = pid_update(&c->cfg[2], &c->st[2], sp_p, c->pitch, g[1], 0, dt);
  u[3] = pid_update(&c->cfg[3], &c->st[3], sp_y, c->yaw, g[2], 0, dt);
  float vs = fmaxf(cosf(c->roll) * cosf(c->pitch), c->tiltcos), k = 1.0f / sqrtf(vs);
  float ach[4];
  mix(c, u[0] * k, u[1], u[2], u[3], c->motor, ach);
  c->st[0].ach = ach[0] / k; c->st[1].ach = ach[1]; c->st[2].ach = ach[2]; c->st[3].ach = ach[3];
  for (int i = 0; i < 4; i++) { float cnt = clampf(c->cmin + (c->motor[i] - c->smin) * c->kcount, c->cmin, c->cmax);
    pwm[i] = (unsigned short)lrintf(cnt); }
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
  c.href = 1.0f; c.h = 1.0f; c.hover = W; c.tiltcos = cosf(0.6f); c.wmin = 1566.6f; c.wmax = 4261;
  c.cmin = 56; c.cmax = 511; c.smin = 1416.5f; c.kcount = 455.0f / (4261.0f - 1416.5f);
  float gs[64][3];
  for (int k = 0; k < 64; k++) { float t = k * 0.005f; gs[k][0] = 0.01f * sinf(3 * t); gs[k][1] = -0.02f * cosf(2 * t); gs[k][2] = 0.003f; }
  float acc[3] = {0.01f, -0.005f, 1.0f};
  unsigned short pwm[4]; unsigned s = 0;
  struct timespec a, b; clock_gettime(CLOCK_MONOTONIC, &a);
  for (int k = 0; k < n; k++) { step(&c, gs[k % 64], acc, 1.0f, k % 8 == 0, 0.005f, 1.0f, 0, 0, 0, pwm); s += pwm[0]; }
  clock_gettime(CLOCK_MONOTONIC, &b);
  fprintf(stderr, "%.1f ns/step\n", ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / n);
  printf("%u\n", s);
  return 0;
}
