"""Task-oriented grasp planning (thesis 4.6.3–4.6.4): task models on keypoint frames, grasp
scores (Eq. 4–8), candidate synthesis with URDF hands and eigengrasps (Algorithm 1), and
lift tests in pybullet.

Modules, one idea each (private helpers in ``_name.py``):

- ``grasp``: :class:`~.grasp.Grasp`, the one grasp value (synthesis, planner, lift test,
  records), and the synthesis ``Placement`` it came from;
- ``hand_spec``, ``hand``: what a hand is (YAML) and the hand in numpy (kinematics, contact
  tests, extent), its URDF read by ``_urdf`` into ``_shapes`` and ``_kinematics``;
- ``task_model``, ``regions``, ``scores``, ``synthesis``, ``planner``: task models, task
  regions, Eq. 4–8, Algorithm 1 with refinement, planning a grasp for a task;
- ``decomposition`` (convex pieces of a mesh, cached as an OBJ), ``mass`` (mass properties),
  ``hand_urdf`` (the hand-only URDF), ``cache`` (where and how cache files are written),
  ``bodies`` (objects and hands as bodies of a ``Physics``), ``lift`` (the lift protocol);
- ``trial``, ``records``, ``heatmap``: a whole trial, its files and the heat-map figure.
"""
