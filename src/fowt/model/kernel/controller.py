"""Blade-pitch controllers (MODEL.md §6, docs/physics.md): the authors' incremental PID and a standard one.

Both are scheduled with GK = 1/(1 + β/β_k) on the base gains
K_p = a_p·2·J̃_R·ω_0·ζ_φ·ω_φn/(η_G·|∂P/∂β|₀) and K_i = a_i·J̃_R·ω_0·ω_φn²/(η_G·|∂P/∂β|₀),
limited to 8°/s and 0–45°.
"""

from __future__ import annotations

from fowt.model import constants as c
from fowt.model.kernel.jit import inline

_KP_BASE = (
    c.CONTROLLER_AP * 2.0 * c.DRIVETRAIN_INERTIA_KGM2 * c.RATED_ROTOR_SPEED_RADPS * c.CONTROLLER_DAMPING
    * c.CONTROLLER_NATURAL_FREQ_RADPS / (c.GEARBOX_RATIO * c.POWER_PITCH_SENSITIVITY_WPRAD)
)
_KI_BASE = (
    c.CONTROLLER_AI * c.DRIVETRAIN_INERTIA_KGM2 * c.RATED_ROTOR_SPEED_RADPS * c.CONTROLLER_NATURAL_FREQ_RADPS**2
    / (c.GEARBOX_RATIO * c.POWER_PITCH_SENSITIVITY_WPRAD)
)


@inline
def scheduled_gains(beta_rad: float) -> tuple[float, float]:
    """Gain-scheduled (K_p, K_i) at pitch β (§6): base gains times 1/(1 + β/β_k)."""
    schedule = 1.0 / (1.0 + beta_rad / c.GAIN_SCHEDULE_PITCH_RAD)
    return _KP_BASE * schedule, _KI_BASE * schedule


@inline
def paper_pid(beta: float, integral: float, error_prev: float, rotor_pre: float, dt: float, kd: float) -> tuple[float, float, float]:
    """The authors' incremental PID (Q6): β ← clamp(β + limit(P + I + D)), using the pre-step speed."""
    kp, ki = scheduled_gains(beta)
    error = rotor_pre - c.RATED_ROTOR_SPEED_RADPS
    integral = integral + dt * ki * c.GEARBOX_RATIO * error
    delta = kp * c.GEARBOX_RATIO * error + integral + kd * (error - error_prev) / dt
    if delta / dt > c.PITCH_RATE_LIMIT_RADPS:
        delta = c.PITCH_RATE_LIMIT_RADPS * dt
    elif delta / dt < -c.PITCH_RATE_LIMIT_RADPS:
        delta = -c.PITCH_RATE_LIMIT_RADPS * dt
    beta = min(max(beta + delta, c.PITCH_MIN_RAD), c.PITCH_MAX_RAD)
    return beta, integral, error


@inline
def standard_pid(beta: float, integral: float, error_prev: float, rotor_now: float, dt: float, kd: float) -> tuple[float, float, float]:
    """Gain-scheduled PID with absolute command, rate and range limits and anti-windup."""
    kp, ki = scheduled_gains(beta)
    error = rotor_now - c.RATED_ROTOR_SPEED_RADPS
    proportional = kp * c.GEARBOX_RATIO * error
    derivative = kd * c.GEARBOX_RATIO * (error - error_prev) / dt
    integral = integral + dt * ki * c.GEARBOX_RATIO * error
    command = proportional + integral + derivative
    max_step = c.PITCH_RATE_LIMIT_RADPS * dt
    applied = min(max(command, beta - max_step), beta + max_step)
    applied = min(max(applied, c.PITCH_MIN_RAD), c.PITCH_MAX_RAD)
    if applied != command:
        integral = applied - proportional - derivative
    return applied, integral, error
