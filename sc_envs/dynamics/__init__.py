"""Pure numerical kernels: dynamics ``f(x, u, params)``, analytic Jacobians, integrators.

SI units throughout (m, s, kg, N, rad). Quaternions are scalar-last, body-to-inertial.
"""
