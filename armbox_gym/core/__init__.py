"""The math of a planar arm, with no simulator and no env: the lowest layer.

- :mod:`~armbox_gym.core.types`: value types (designs, evaluations, outcomes) and array aliases.
- :mod:`~armbox_gym.core.kernels`: the compiled (numba) kernels of the two modules below.
- :mod:`~armbox_gym.core.kinematics`: forward kinematics (eq. 1), Jacobians (eqs. 2-3),
  pseudo-inverse (eq. 5), null-space projector (eq. 4), manipulability (eqs. 28, 31-32).
- :mod:`~armbox_gym.core.controller`: the multi-point null-space law (eq. 20), repelling
  velocities (eqs. 23-24) and COAR (eqs. 21-22).
- :mod:`~armbox_gym.core.metrics`: a trajectory's measures (eqs. 26-30) and the selection score
  P (eq. 25).
- :mod:`~armbox_gym.core.design_space`: link-length designs and the search's two-link moves.

Nothing here imports pymunk or gymnasium. Units: centimetres, radians, control steps.
"""
