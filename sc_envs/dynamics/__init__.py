"""Pure numerical kernels, each written once: dynamics ``f(x, u, params)``, analytic
Jacobians, integrators, on plain floats and arrays (the envs and the planners import them).

- ``vectors``, ``quaternion``: 3-vector and unit-quaternion algebra (Sec. 2.2);
- ``attitude``: the batched gyrostat (3.3), its Jacobians and the ADCS metrics;
  ``gyrostat``: its scalar form (float-level RK4 control step with wheel saturation);
- ``orbital``, ``orbit_elements``, ``orbit_geometry``, ``atmosphere``, ``low_thrust``: LEO
  dynamics with J2 and drag, orbital elements, the Edelbaum / rocket-equation bounds;
  ``leo_rtn``: the orbit-raise env's RK4 step with RTN thrust, scalar and batched;
  ``elementwise``: ``math`` functions mapped over arrays, so that a batched kernel gives the
  bits of its scalar twin;
- ``planar``, ``planar_chain``: the planar model (6.7) of the areostationary chain, batched
  and fused; ``solar_sail``: the sail dynamics (App. C.4); ``integrators``: RK4 and
  ``solve_ivp`` propagation.

SI units throughout (m, s, kg, N, rad). Quaternions are scalar-last, body-to-inertial.
"""
