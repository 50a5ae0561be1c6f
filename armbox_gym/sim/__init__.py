"""The arm in its world: the pymunk world, the test trajectory, design evaluation, calibration.

- :mod:`~armbox_gym.sim.world`: the pymunk space holding the arm and the enclosure; it answers
  geometric questions (clearances, contacts).
- :mod:`~armbox_gym.sim.evaluation`: the paper's test trajectory (enter t0, reach t1, follow
  t2) on a world, and :func:`~armbox_gym.sim.evaluation.evaluate_design`.
- :mod:`~armbox_gym.sim.calibrate`: repelling-field settings found by trial trajectories.

Units: centimetres, radians, control steps.
"""
