#include "codegen/c_template.hpp"

namespace buckrl::codegen {

// The controller step of rl::DqnPolicy (policy.cpp), rl::ObservationBuilder, rl::Modulator
// (mdp.cpp) and control::DoubleLoopPi (pi.cpp) in C99, statement for statement, in float32.
// @NAME@ marks what export fills in; the critic (@CRITIC@) is the variant's.
const char* const kHeaderTemplate = R"C(/* @BANNER@ */
#ifndef BUCKRL_CONTROLLER_H
#define BUCKRL_CONTROLLER_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The double-loop PI of the law (cascade signal): integrators and the takeover flags. */
typedef struct {
  float voltage_integral_a; /* integral part of the current reference (A) */
  float current_integral;   /* integral part of the duty */
  float iref_a;             /* current reference (A) */
  float resume_a;           /* current the next update resumes at (A), if has_resume */
  int32_t has_resume;
  int32_t track_on_update;  /* the last period ran the pinned current loop */
  float reference_v;        /* soft-start: the voltage loop's reference (V), if has_reference */
  int32_t has_reference;
} buckrl_pi;

/* Everything the controller keeps between periods: no other storage is written. */
typedef struct {
  int32_t started;          /* 0 until the first step (which resets the histories) */
  int32_t phase;            /* periods since the last agent step, 0..periods_per_step-1 */
  int32_t action;           /* action of the last agent step, -1 before the first */
  float duty;               /* duty held until the next agent step */
  float vo_prev_v;          /* observation: vo one agent step ago (V) */
  float e_integral_v_s;     /* observation: clipped integral of e (V s) */
  int32_t first;            /* observation: no derivative on the first step */
  float e_prev_v;           /* feedback law: the last error (V) */
  float integral_v_s;       /* feedback law: conditional integral of e (V s) */
  float level;              /* the law's last duty (modulating level m) */
  int32_t holding, reached, excursion, overrode; /* cascade supervisor */
@EXCURSION_STATE@  float settled_s;          /* cascade: time inside the band while holding (s) */
  float vo_last_v, il_last_a; /* cascade: last sample, for the load-current estimate */
  buckrl_pi pi, pi_before;  /* cascade: the law, and its state before this step's update */
} buckrl_state;

/* Resets the controller; the first buckrl_step after it takes its histories from its sample. */
void buckrl_init(buckrl_state *s);
/* One switching period: the sampled output voltage vo_v (V), inductor current il_a (A) and
 * input voltage vin_v (V) at the period's start in, the period's duty in [0, 1] out. Call it
 * once per period (@FREQUENCY_HZ@ Hz); it decides every @PERIODS_PER_STEP@ period(s). */
float buckrl_step(buckrl_state *s, float vo_v, float il_a, float vin_v);
/* The action of the last agent step (0..@NUM_ACTIONS@-1), -1 before the first. */
int32_t buckrl_action(const buckrl_state *s);
/* sizeof(buckrl_state), for loaders that do not include this header. */
uint32_t buckrl_state_size(void);
/* "f32" or "q15": which critic this build holds. */
const char *buckrl_variant(void);

#ifdef __cplusplus
}
#endif

#endif
)C";

const char* const kSourceTemplate = R"C(/* @BANNER@ */
#include "buckrl_controller.h"

/* ---- the MDP, as trained ---- */
#define NUM_OBS @NUM_OBS@
#define NUM_ACTIONS @NUM_ACTIONS@
#define PERIODS_PER_STEP @PERIODS_PER_STEP@
#define SIGNAL @SIGNAL@          /* 0 constant level, 1 feedback law, 2 cascade PI */
#define CARRIER @CARRIER@         /* 1: d = clamp(1/2 + (m - xi)/zeta), 0: fixed duties */
#define LAW_AT_STARTUP @LAW_AT_STARTUP@
#define TOWARD_VREF @TOWARD_VREF@
#define ONCE_PER_EXCURSION @ONCE_PER_EXCURSION@

#define kAgentDtS (@AGENT_DT_S@)   /* agent sample time (s) */
#define kVrefV (@VREF_V@)          /* voltage reference (V) */

/* Observation: feature codes 0 vo, 1 vo_delay, 2 dvo_dt, 3 e, 4 e_delay, 5 de_dt, 6 il,
 * 7 e_integral, 8 prev_duty, with their scales. */
static const int32_t kFeatures[NUM_OBS] = {@FEATURES@};
#define kVoScaleV (@VO_SCALE_V@)
#define kEScaleV (@E_SCALE_V@)
#define kEClip (@E_CLIP@)
#define kDvdtScaleVPerS (@DVDT_SCALE@)
#define kIlScaleA (@IL_SCALE_A@)
#define kEIntScaleVS (@E_INT_SCALE@)

/* Actions: carrier level and amplitude (carrier) or the duty itself. */
#if CARRIER
static const float kXi[NUM_ACTIONS] = {@XI@};
static const float kZeta[NUM_ACTIONS] = {@ZETA@};
#else
static const float kDutyOf[NUM_ACTIONS] = {@DUTIES@};
#endif
#define kModulation (@MODULATION@)
#define kCurrentLimitA (@CURRENT_LIMIT_A@) /* pulse skipping, 0 = none */

/* Feedback law m = modulation - (kp e + kd de/dt + ki integral). */
#define kKpPerV (@KP@)
#define kKdSPerV (@KD@)
#define kKiPerVS (@KI@)
#define kIntegralBandV (@INTEGRAL_BAND_V@)
#define kIntegralLimit (@INTEGRAL_LIMIT@)

/* Cascade: the double-loop PI and its supervisor. */
#define kKvp (@KVP@)  /* A/V */
#define kKvi (@KVI@)  /* A/(V s) */
#define kKcp (@KCP@)  /* 1/A */
#define kKci (@KCI@)  /* 1/(A s) */
#define kCurrentMaxA (@CURRENT_MAX_A@)
#define kCurrentMinA (@CURRENT_MIN_A@)
#define kSoftStartGain (@SOFT_START_GAIN@) /* per-period step of the soft-start filter (0 = none) */
#define kSoftStartSnapV (@SOFT_START_SNAP_V@) /* the reference snaps to Vref this close (V) */
#define kLawBandV (@LAW_BAND_V@)
#define kLawSettleS (@LAW_SETTLE_S@)
#define kCapacitanceF (@CAPACITANCE_F@)

static float clampf(float x, float lo, float hi) { return x < lo ? lo : (x > hi ? hi : x); }
#if SIGNAL != 0
static float absf(float x) { return x < 0.0f ? -x : x; }
#endif

/* ---- the critic: Q of every action, the first best one ---- */
@CRITIC@
static void pi_reset(buckrl_pi *p) {
  p->voltage_integral_a = 0.0f;
  p->current_integral = 0.0f;
  p->iref_a = 0.0f;
  p->resume_a = 0.0f;
  p->has_resume = 0;
  p->track_on_update = 0;
  p->reference_v = 0.0f;
  p->has_reference = 0;
}

#if SIGNAL == 2
/* ---- the double-loop PI (clamping anti-windup) ---- */
static float integrate_clamped(float integral, float increment, float p, float error, float lo,
                               float hi) {
  const float next = integral + increment;
  if (error > 0.0f && p + next > hi) return integral > hi - p ? integral : hi - p;
  if (error < 0.0f && p + next < lo) return integral < lo - p ? integral : lo - p;
  return next;
}

static float pi_current_loop(buckrl_pi *p, float il_a) {
  const float ei = p->iref_a - il_a;
  p->current_integral =
      integrate_clamped(p->current_integral, kKci * ei * kAgentDtS, kKcp * ei, ei, 0.0f, 1.0f);
  return clampf(kKcp * ei + p->current_integral, 0.0f, 1.0f);
}

/* The voltage loop's error after advancing the soft-start reference. */
static float pi_voltage_error(buckrl_pi *p, float vo_v) {
  if (kSoftStartGain == 0.0f) return kVrefV - vo_v;
  if (!p->has_reference) {
    p->reference_v = vo_v < kVrefV ? vo_v : kVrefV;
    p->has_reference = 1;
  }
  p->reference_v += (kVrefV - p->reference_v) * kSoftStartGain;
  if (absf(kVrefV - p->reference_v) < kSoftStartSnapV) p->reference_v = kVrefV;
  return p->reference_v - vo_v;
}

static float pi_update(buckrl_pi *p, float vo_v, float il_a) {
  const float ev = pi_voltage_error(p, vo_v);
  if (p->track_on_update) {
    const float from_a = p->has_resume ? p->resume_a : il_a;
    p->voltage_integral_a = clampf(from_a, kCurrentMinA, kCurrentMaxA) - kKvp * ev;
    p->track_on_update = 0;
    p->has_resume = 0;
  }
  p->voltage_integral_a = integrate_clamped(p->voltage_integral_a, kKvi * ev * kAgentDtS,
                                            kKvp * ev, ev, kCurrentMinA, kCurrentMaxA);
  p->iref_a = clampf(kKvp * ev + p->voltage_integral_a, kCurrentMinA, kCurrentMaxA);
  return pi_current_loop(p, il_a);
}

/* Full on (up) or full off within the current clamp: the current loop alone. */
static float pi_update_pinned(buckrl_pi *p, float vo_v, float il_a, int up) {
  (void)pi_voltage_error(p, vo_v); /* the soft-start's time passes under an override too */
  p->iref_a = up ? kCurrentMaxA : kCurrentMinA;
  p->has_resume = 0;
  p->track_on_update = 1;
  return pi_current_loop(p, il_a);
}
#endif

/* ---- the modulating level m and the period's duty ---- */
static float law_level(buckrl_state *s, float vo_v, float il_a) {
#if SIGNAL == 2
  if (s->overrode && kCapacitanceF > 0.0f) {
    s->pi.resume_a =
        0.5f * (s->il_last_a + il_a) - kCapacitanceF * (vo_v - s->vo_last_v) / kAgentDtS;
    s->pi.has_resume = 1;
  }
  s->vo_last_v = vo_v;
  s->il_last_a = il_a;
  s->pi_before = s->pi;
  s->level = pi_update(&s->pi, vo_v, il_a);
#elif SIGNAL == 1
  const float e = vo_v - kVrefV;
  const float de_dt = (e - s->e_prev_v) / kAgentDtS;
  (void)il_a;
  s->e_prev_v = e;
  if (absf(e) < kIntegralBandV) s->integral_v_s += e * kAgentDtS;
  if (kKiPerVS > 0.0f)
    s->integral_v_s =
        clampf(s->integral_v_s, -kIntegralLimit / kKiPerVS, kIntegralLimit / kKiPerVS);
  s->level = kModulation - (kKpPerV * e + kKdSPerV * de_dt + kKiPerVS * s->integral_v_s);
#else
  (void)vo_v;
  (void)il_a;
  s->level = kModulation;
#endif
  return s->level;
}

static float action_duty(int32_t a, float m) {
#if CARRIER
  return clampf(0.5f + (m - kXi[a]) / kZeta[a], 0.0f, 1.0f);
#else
  (void)m;
  return kDutyOf[a];
#endif
}

static float finish(buckrl_state *s, float duty, float vo_v, float il_a) {
#if SIGNAL == 2
  const int in_band = absf(vo_v - kVrefV) < kLawBandV;
  int up, away, is_law;
  (void)il_a;
  if (in_band && s->excursion) {
    s->excursion = 0;
#if ONCE_PER_EXCURSION
    s->handed_back = 0;
#endif
    s->holding = kLawSettleS > 0.0f;
    s->settled_s = 0.0f;
  }
  if (s->holding) {
    s->reached = s->reached || vo_v >= kVrefV;
    s->settled_s = s->reached && in_band ? s->settled_s + kAgentDtS : 0.0f;
    s->holding = !(s->reached && s->settled_s >= kLawSettleS - 0.5f * kAgentDtS);
  }
  up = duty > s->level;
  away = TOWARD_VREF && (up ? vo_v > kVrefV : vo_v < kVrefV);
  is_law = absf(duty - s->level) <= 1e-6f; /* the law action's duty equals m up to rounding */
  s->overrode = !(in_band || s->holding || is_law || away);
#if ONCE_PER_EXCURSION
  s->overrode = s->overrode && !s->handed_back; /* the law has run: it keeps the excursion */
  s->handed_back = s->handed_back || (s->excursion && !s->overrode);
#endif
  s->excursion = s->excursion || s->overrode;
  if (!s->overrode) return s->level;
  s->pi = s->pi_before; /* this period runs the pinned current loop instead of the law */
  return pi_update_pinned(&s->pi, vo_v, il_a, up);
#else
  (void)s;
  (void)vo_v;
  return kCurrentLimitA > 0.0f && il_a >= kCurrentLimitA ? 0.0f : duty;
#endif
}

/* ---- the observation (eq. 11 and the configured extras) ---- */
static void observe(buckrl_state *s, float vo_v, float il_a, float *out) {
  const float e = vo_v - kVrefV;
  const float e_prev = s->vo_prev_v - kVrefV;
  const float dvdt = s->first ? 0.0f : (vo_v - s->vo_prev_v) / kAgentDtS;
  int32_t i;
  s->e_integral_v_s = clampf(s->e_integral_v_s + e * kAgentDtS, -kEClip * kEIntScaleVS,
                             kEClip * kEIntScaleVS);
  for (i = 0; i < NUM_OBS; ++i) {
    float v = 0.0f;
    switch (kFeatures[i]) {
      case 0: v = vo_v / kVoScaleV; break;
      case 1: v = s->vo_prev_v / kVoScaleV; break;
      case 2:
      case 5: v = clampf(dvdt / kDvdtScaleVPerS, -kEClip, kEClip); break;
      case 3: v = clampf(e / kEScaleV, -kEClip, kEClip); break;
      case 4: v = clampf(e_prev / kEScaleV, -kEClip, kEClip); break;
      case 6: v = il_a / kIlScaleA; break;
      case 7: v = s->e_integral_v_s / kEIntScaleVS; break;
      default: v = s->duty; break;
    }
    out[i] = v;
  }
  s->vo_prev_v = vo_v;
  s->first = 0;
}

void buckrl_init(buckrl_state *s) {
  s->started = 0;
  s->phase = 0;
  s->action = -1;
  s->duty = 0.0f;
  s->vo_prev_v = 0.0f;
  s->e_integral_v_s = 0.0f;
  s->first = 1;
  s->e_prev_v = 0.0f;
  s->integral_v_s = 0.0f;
  s->level = 0.0f;
  s->holding = s->reached = s->excursion = s->overrode = 0;
#if ONCE_PER_EXCURSION
  s->handed_back = 0;
#endif
  s->settled_s = 0.0f;
  s->vo_last_v = s->il_last_a = 0.0f;
  pi_reset(&s->pi);
  pi_reset(&s->pi_before);
}

float buckrl_step(buckrl_state *s, float vo_v, float il_a, float vin_v) {
  (void)vin_v; /* the trained MDP does not read it */
  if (!s->started) {
    s->started = 1;
    s->vo_prev_v = vo_v;
    s->e_integral_v_s = 0.0f;
    s->first = 1;
    s->e_prev_v = vo_v - kVrefV;
    s->integral_v_s = 0.0f;
    pi_reset(&s->pi);
    s->reached = s->overrode = s->excursion = 0;
#if ONCE_PER_EXCURSION
    s->handed_back = 0;
#endif
    s->holding = LAW_AT_STARTUP;
    s->settled_s = 0.0f;
  }
  if (s->phase == 0) {
    float obs[NUM_OBS];
    int32_t a;
    observe(s, vo_v, il_a, obs);
    a = critic_argmax(obs);
    s->duty = finish(s, action_duty(a, law_level(s, vo_v, il_a)), vo_v, il_a);
    s->action = a;
  }
  s->phase = s->phase + 1 == PERIODS_PER_STEP ? 0 : s->phase + 1;
  return s->duty;
}

int32_t buckrl_action(const buckrl_state *s) { return s->action; }
uint32_t buckrl_state_size(void) { return (uint32_t)sizeof(buckrl_state); }
const char *buckrl_variant(void) { return "@VARIANT@"; }
)C";

}  // namespace buckrl::codegen
