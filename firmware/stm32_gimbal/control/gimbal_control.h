/*
 * Cascaded gimbal axis controller (pure C, no register access; compiles on
 * the host). The thesis' Fig. 3.4: an outer position-loop PID producing a
 * velocity setpoint, an inner velocity-loop PD (+ optional I) producing the
 * motor command, commutated by voltage-mode FOC from the encoder's
 * electrical angle. Around it: the mode logic (DISABLED, HOLD, ANGLE,
 * VELOCITY, SWEEP), setpoint profiles, soft and hard angle limits, the
 * command timeout, encoder plausibility and electrical alignment.
 *
 * Host API (firmware ISR, simulator, tests):
 *
 *   gc_params p;  gc_default_params(&p);   // then adjust
 *   gc_controller c;  gc_init(&c, &p);
 *   gc_arm(&c, &why);                        // aligns on the first arm, then HOLD
 *   gc_set_command(&c, &cmd, &why);          // mode + setpoints
 *   every inner tick (p.inner_hz):  gc_tick(&c, encoder_count, &out);
 *       or separately: gc_inner_step() each tick and gc_outer_step() every
 *       p.outer_divider ticks (gc_tick does exactly that)
 *   gc_host_alive(&c);                       // on every valid host message
 *   gc_get_state(&c, &state);                // telemetry, faults
 *
 * Concurrency: none inside. The firmware calls gc_tick from the control
 * interrupt and everything else from the main loop with that interrupt
 * masked (BASEPRI); see app/gimbal_app.c.
 *
 * Units: joint angle [rad] (encoder angle minus zero_offset), rates [rad/s],
 * torque [N m], time [s] unless a name says _ms/_us/_hz.
 */
#ifndef GIMBAL_CONTROL_H
#define GIMBAL_CONTROL_H

#include <stdint.h>

#include "gc_blocks.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Fault bits; bits 0-15 equal robobim/GimbalStatus FAULT_*. */
#define GC_FAULT_COMMAND_TIMEOUT 0x0001u /* no command within the timeout: HOLD, then DISABLED */
#define GC_FAULT_HARD_LIMIT 0x0002u      /* angle beyond the hard trip limit */
#define GC_FAULT_ENCODER_JUMP 0x0004u    /* implausible encoder step between two samples */
#define GC_FAULT_ENCODER_STALE 0x0008u   /* encoder frozen while the motor is driven hard */
#define GC_FAULT_WATCHDOG_RESET 0x0010u  /* last reset was the independent watchdog (until arm) */
#define GC_FAULT_CONTROL_OVERRUN 0x0020u /* a control tick missed its deadline (until arm) */
#define GC_FAULT_CLOCK_FALLBACK 0x0040u  /* HSE did not start, running on HSI */
#define GC_FAULT_INTERNAL 0x0080u        /* non-finite controller state (bug guard) */
#define GC_FAULT_ALIGN 0x0100u           /* electrical alignment failed (rotor did not follow) */
/* Every fault bit with its name, X(mask, "name"): the one list the host
 * driver's names and the tests use (robobim/GimbalStatus FAULT_* must equal
 * these; test/unit/test_gimbal_faults.cpp checks it). */
#define GC_FAULT_LIST(X)                                                                  \
  X(GC_FAULT_COMMAND_TIMEOUT, "command_timeout")                                          \
  X(GC_FAULT_HARD_LIMIT, "hard_limit")                                                    \
  X(GC_FAULT_ENCODER_JUMP, "encoder_jump")                                                \
  X(GC_FAULT_ENCODER_STALE, "encoder_stale")                                              \
  X(GC_FAULT_WATCHDOG_RESET, "watchdog_reset")                                            \
  X(GC_FAULT_CONTROL_OVERRUN, "control_overrun")                                          \
  X(GC_FAULT_CLOCK_FALLBACK, "clock_fallback")                                            \
  X(GC_FAULT_INTERNAL, "internal")                                                        \
  X(GC_FAULT_ALIGN, "align_failed")
/* Faults that disarm and stay until an explicit arm. */
#define GC_FAULTS_TRIP                                                                   \
  (GC_FAULT_COMMAND_TIMEOUT | GC_FAULT_HARD_LIMIT | GC_FAULT_ENCODER_JUMP |              \
   GC_FAULT_ENCODER_STALE | GC_FAULT_INTERNAL | GC_FAULT_ALIGN)

/* Events for the communication layer (gc_take_events). */
#define GC_EV_TIMEOUT_HOLD 0x01u  /* command timeout: switched to HOLD */
#define GC_EV_TIMEOUT_TRIP 0x02u  /* still no command: DISABLED, fault latched */
#define GC_EV_FAULT 0x04u         /* a tripping fault was latched */
#define GC_EV_ALIGNED 0x08u       /* electrical alignment finished */

enum { GC_MODE_DISABLED = 0, GC_MODE_HOLD, GC_MODE_ANGLE, GC_MODE_VELOCITY, GC_MODE_SWEEP };

typedef enum { GC_OK = 0, GC_ERR_STATE, GC_ERR_RANGE } gc_status;

typedef struct {
  /* timing */
  uint32_t inner_hz;        /* inner (velocity) loop rate; must divide 1 000 000 */
  uint32_t outer_divider;   /* outer (position) loop every N inner ticks */
  /* motor and bridge (voltage mode: no current sensing) */
  uint32_t pole_pairs;
  float phase_resistance;   /* [ohm] phase to neutral */
  float torque_constant;    /* [N m/A] per q-axis current amplitude */
  float bus_voltage;        /* [V] */
  float max_torque;         /* [N m] torque command limit (current limit * kt) */
  float torque_slew;        /* [N m/s] rate limit of the torque command */
  float bemf_feedforward;   /* 0..1: fraction of the back-EMF added to the voltage */
  float inertia;            /* [kg m^2] for the acceleration feed-forward (0 = off) */
  /* encoder */
  uint32_t encoder_cpr;     /* counts per revolution (x4 quadrature) */
  int32_t encoder_dir;      /* +1 or -1: counts up = positive joint angle */
  float encoder_max_rate;   /* [rad/s] faster apparent motion is a jump fault */
  float stale_time;         /* [s] no count change while motion or full torque is asked -> fault */
  float pll_bandwidth;      /* [rad/s] velocity estimator */
  /* joint limits (joint angle = encoder angle - zero_offset) */
  float soft_limit;         /* [rad] setpoints clamped to +-soft_limit */
  float hard_limit;         /* [rad] beyond +-hard_limit: trip */
  float max_velocity;       /* [rad/s] outer-loop output clamp and profile speed */
  float max_acceleration;   /* [rad/s^2] profile acceleration */
  float zero_offset;        /* [rad] encoder angle at joint angle 0 */
  float sweep_turn_fraction;/* SWEEP reverses within this fraction of the span at each end */
  float following_error;    /* [rad] profile re-plans from the axis beyond this lag */
  /* outer position PID: rad -> rad/s */
  float pos_kp, pos_ki, pos_kd, pos_d_cutoff_hz, pos_i_limit;
  /* inner velocity PID: rad/s -> N m */
  float vel_kp, vel_ki, vel_kd, vel_d_cutoff_hz, vel_i_limit;
  /* safety */
  uint32_t timeout_ms;      /* command timeout -> HOLD */
  uint32_t hold_ms;         /* then this long in HOLD -> DISABLED + fault */
  /* electrical alignment on the first arm */
  float align_voltage;      /* fraction of the linear voltage range */
  float align_time;         /* [s] both phases together */
} gc_params;

typedef struct {
  uint8_t mode;             /* GC_MODE_* */
  float angle;              /* ANGLE target [rad] */
  float velocity;           /* VELOCITY rate; ANGLE slew limit (0 = max_velocity) */
  float sweep_lo, sweep_hi; /* SWEEP reversal angles [rad] */
  float sweep_rate;         /* SWEEP speed between reversals [rad/s] (> 0) */
} gc_command;

typedef struct {
  float duty[3];            /* phase duty cycles in [0, 1] */
  uint8_t enable;           /* 0: bridge off (high impedance) */
} gc_output;

typedef struct {
  uint64_t time_us;         /* controller clock: inner ticks * 1e6 / inner_hz */
  uint8_t mode;             /* GC_MODE_* */
  uint8_t armed;
  uint8_t aligning;
  uint8_t aligned;
  float angle;              /* estimated joint angle */
  float velocity;           /* estimated joint rate */
  float angle_setpoint;     /* profile position (outer-loop setpoint) */
  float velocity_setpoint;  /* outer-loop output (inner-loop setpoint) */
  float torque_command;     /* [N m] */
  float motor_command;      /* q voltage / linear range, [-1, 1] */
  uint32_t faults;
  uint32_t overruns;
} gc_state;

typedef struct {
  gc_params p;
  uint8_t params_invalid;
  /* derived */
  float dt_inner, dt_outer, counts_to_rad, rad_to_counts, inv_vmax_phase, max_count_step;
  uint32_t us_per_tick;
  /* clock */
  uint64_t ticks;
  uint32_t outer_phase;
  /* estimator */
  int32_t last_count;
  uint8_t have_count;
  float theta_enc;          /* raw encoder angle [rad] */
  gc_pll pll;               /* observer of the joint angle */
  uint32_t stale_ticks;     /* since the last count change */
  float stale_expected;     /* counts of motion asked for since then */
  uint8_t stale_saturated;  /* torque saturated all that time */
  /* modes */
  uint8_t armed, mode;
  gc_command cmd;
  gc_command pending;
  uint8_t pending_valid;
  float hold_target, sweep_target;
  gc_traj traj;
  float accel_ff;
  float angle_sp, vel_sp;
  /* alignment */
  uint8_t aligned, aligning;
  uint32_t align_tick;
  float align_sum_a, align_sum_b;
  uint32_t align_n_a, align_n_b;
  float elec_offset;
  int8_t elec_dir;
  /* loops */
  gc_pid pos_pid, vel_pid;
  float torque_cmd, motor_cmd;
  int8_t downstream_sat;    /* torque not delivered (slew/voltage limit): -1, 0, +1 */
  /* safety */
  uint64_t last_alive_tick;
  uint8_t timeout_stage;    /* 0 ok, 1 HOLD after timeout */
  uint32_t faults;
  uint32_t events;
  uint32_t overruns;
} gc_controller;

/* Defaults for the RoboBIM gimbal (GM4108-class motor, VLP-32C payload;
 * see firmware/stm32_gimbal/README.md for where the numbers come from). */
void gc_default_params(gc_params* p);
/* Checks a parameter set; returns NULL if usable, else what is wrong. */
const char* gc_check_params(const gc_params* p);
/* Initialises (disarmed). Returns GC_ERR_RANGE with bad params (the
 * controller then stays disarmed with GC_FAULT_INTERNAL). */
gc_status gc_init(gc_controller* c, const gc_params* p);

/* Clears latched faults and arms (HOLD at the current angle). The first arm
 * runs the electrical alignment (~align_time) before HOLD. Refused (state)
 * while the axis is beyond the hard limit. */
gc_status gc_arm(gc_controller* c, const char** why);
void gc_disarm(gc_controller* c);
/* Sets the mode. DISABLED disarms; other modes need the axis armed. During
 * the alignment the command is kept and applied when it ends. */
gc_status gc_set_command(gc_controller* c, const gc_command* cmd, const char** why);
/* Gains take effect at the next tick; integrators are kept (bounded). */
void gc_set_gains(gc_controller* c, float pos_kp, float pos_ki, float pos_kd, float vel_kp,
                  float vel_ki, float vel_kd);
/* Limits and zero offset: only while disarmed. */
gc_status gc_set_limits(gc_controller* c, float soft, float hard, float vmax, float amax,
                        float zero_offset, const char** why);
void gc_set_timeouts(gc_controller* c, uint32_t timeout_ms, uint32_t hold_ms);
/* A valid host message arrived: restarts the command timeout. */
void gc_host_alive(gc_controller* c);
/* Platform-reported conditions (GC_FAULT_CLOCK_FALLBACK, _WATCHDOG_RESET). */
void gc_set_platform_faults(gc_controller* c, uint32_t bits);
/* The platform saw a control tick miss its deadline. */
void gc_report_overrun(gc_controller* c);

/* One inner tick: encoder -> estimator -> (outer loop every outer_divider
 * ticks) -> velocity loop -> commutation. */
void gc_tick(gc_controller* c, int32_t encoder_count, gc_output* out);
/* The two halves of gc_tick for callers that schedule the loops themselves. */
void gc_inner_step(gc_controller* c, int32_t encoder_count, gc_output* out);
void gc_outer_step(gc_controller* c);

void gc_get_state(const gc_controller* c, gc_state* s);
/* Returns and clears the GC_EV_* bits raised since the last call. */
uint32_t gc_take_events(gc_controller* c);

#ifdef __cplusplus
}
#endif

#endif
