"""The turbine model: physics settings, constants, rotor tables, the NumPy reference and the integrator."""
