"""Layout of the kernels' parameter vector (float64), built by :func:`fowt.model.integrate.kernel_parameters`,
and the kernels' fixed sizes (light: the config checks its limits against them without numba)."""

#: Most wave components a trajectory may have: its work arrays live on the stack.
MAX_COMPONENTS = 1024

P_DRAG_FACTOR = 0  # 2 (Q1) or 1
P_PARALLEL_SIGN = 1  # +1 (Q2) or -1
P_BUOYANCY_QUIRK = 2  # 1 (Q3) or 0
P_WAVE_DIRECTION = 3  # +1 toward +zeta (Q4a) or -1
P_VERTICAL_SIGN = 4  # +1 (Q4b: upward kinematics used as is) or -1
P_NEAREST = 5  # 1 nearest-neighbour lookup (Q7) or 0 bilinear
P_INCREMENTAL_PID = 6  # 1 (Q6) or 0
P_TENSION_QUIRK = 7  # 1 (Q8) or 0
P_DEPTH_QUIRK = 8  # 1 (Q11) or 0
P_SIGNED_POWERS = 9  # 1 (Q12) or 0
P_AXIAL_INERTIA = 10  # 0 (Q13) or 1
P_GENERATOR_TORQUE = 11  # N m
P_FIXED_PITCH = 13  # rad, NaN when the controller is on
P_INITIAL_PITCH = 14  # rad
P_WAVE_F0 = 15  # Hz, first component
P_WAVE_DF = 16  # Hz, component spacing
P_WAVE_KAPPA = 17  # (2π)²/g (rad/m per Hz²)
P_OUTPUT_X = 18  # m, Betti-frame position of the output elevation
N_PARAMS = 19
