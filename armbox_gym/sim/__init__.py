"""The arm in its world: the pymunk world, the test trajectory, the compiled step, evaluation.

- :mod:`~armbox_gym.sim.world`: the pymunk space holding the arm and the enclosure; it answers
  geometric questions (clearances, contacts, the walls' repelling fields).
- :mod:`~armbox_gym.sim.task`: the paper's test trajectory (enter t0, reach t1, follow t2), a
  task handed a world.
- :mod:`~armbox_gym.sim.step`: one control step of one arm (``advance``), written once in
  numba, the step of the compiled evaluator (:mod:`~armbox_gym.sim.compiled`) and of the native
  vector env (:mod:`~armbox_gym.sim.compiled_step`, with the env's reward and observation);
  their constants and row columns in :mod:`~armbox_gym.sim.codes`, the scene as named arrays in
  :mod:`~armbox_gym.sim.scene_arrays` (no pymunk on this path: the world is its oracle).
- :mod:`~armbox_gym.sim.evaluation`: :func:`~armbox_gym.sim.evaluation.evaluate_design`, the
  task under the null-space controller, with the process's caches.

(The repelling fields found by trial trajectories are a strategy of the set-up:
:mod:`agents.setup.calibrate`.)

Units: centimetres, radians, control steps.
"""
