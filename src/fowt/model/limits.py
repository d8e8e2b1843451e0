"""The physical envelope of the model: the valid range of each physical input and the bounds a
trajectory must stay within to be a result.

The ranges come from the turbine and the model (MODEL.md): they are what the reduced Betti model of
the NREL 5MW TLP can meaningfully integrate, not the paper's values. The study config model
(:mod:`fowt.pipeline.library`) states them as field ranges (so they are in the JSON schema), the
command line checks its flags against the same fields, and :mod:`fowt.simulate` checks the wind
samples and the integrated trajectories against them.
"""

from __future__ import annotations

import math

#: Mean hub-height wind (m/s): from the NREL 5MW's cut-in speed to the IEC 61400-1 class I reference
#: (50-year 10-min mean) wind speed.
MEAN_WIND_MPS = (3.0, 50.0)
#: Any wind sample, synthetic, constant or from a file (m/s): above zero (the rotor's tip-speed ratio
#: divides by it) and at most the IEC class I 50-year extreme 3-s gust, 1.4 x 50 m/s.
WIND_SAMPLE_MPS = (0.1, 70.0)
#: Hub height (m): the NREL 5MW's is 90 m; the IEC wind profile is meant for rotor heights.
HUB_HEIGHT_M = (10.0, 300.0)
#: Constant generator torque on the high-speed shaft (N·m): up to about twice the NREL 5MW's maximum
#: generator torque (47 403 N·m; the paper holds 43 093.55 N·m).
GENERATOR_TORQUE_NM = (0.0, 100_000.0)
#: Derivative gain K_d of the blade-pitch controller: the paper's K_d sweep covers 0.02 .. 1; K_d/dt
#: acts as a proportional gain (3.75 at the paper's 0.1874), so beyond 10 the pitch only slams between limits.
DERIVATIVE_GAIN = (0.0, 10.0)
#: Initial blade pitch (rad): the controller clamps the pitch to 0 .. 45 degrees.
INITIAL_BLADE_PITCH_RAD = (0.0, math.pi / 4)
#: A fixed blade pitch (rad): 0 (fine pitch) .. 90 degrees (feathered).
FIXED_BLADE_PITCH_RAD = (0.0, math.pi / 2)
#: RK4 step (s): the fastest platform mode (heave, period of a few seconds) diverges beyond about 1 s;
#: 0.5 s is the largest step whose trajectories stay bounded.
DT_S = (1e-4, 0.5)
#: JONSWAP peak enhancement factor: 1 is Pierson-Moskowitz, DNV's range ends at 7.
JONSWAP_GAMMA = (1.0, 7.0)
#: Significant wave height of a given sea state (m): the largest measured seas are about 20 m.
SIGNIFICANT_WAVE_HEIGHT_M = (0.01, 30.0)
#: Peak period of a given sea state (s): from short wind sea to the longest swell.
PEAK_PERIOD_S = (1.0, 30.0)
#: The wave band's ends as multiples of the Pierson-Moskowitz peak frequency.
WAVE_BAND_FPM = (0.01, 20.0)

#: What a trajectory that leaves :data:`TRAJECTORY_ENVELOPE` does: ``stop`` the run with an error
#: naming it, or ``exclude`` it (its values NaN, its trial and reason in a ``diverged_trials`` attribute).
DIVERGED_MODES: tuple[str, ...] = ("stop", "exclude")

#: Bounds of a trajectory (output frame and units of fowt.variables) beyond which it has left the
#: model's validity: a surge or heave beyond the tendons' geometry (151.73 m unstretched, anchors
#: 27 m off the axis), a platform pitch of tens of degrees, a rotor spinning at five times rated.
#: Every variable must also stay finite.
TRAJECTORY_ENVELOPE = {
    "surge": (-100.0, 100.0),
    "heave": (-50.0, 50.0),
    "pitch": (-45.0, 45.0),
    "rotor_speed": (-60.0, 60.0),
    "blade_pitch": (-1.0, 91.0),
}


def describe_range(bounds: tuple[float, float], unit: str, scale: float = 1.0) -> str:
    """``"use a number from <low> to <high> <unit>"`` with the bounds multiplied by ``scale``."""
    low, high = (value * scale for value in bounds)
    return f"use a number from {low:g} to {high:g} {unit}".rstrip()
