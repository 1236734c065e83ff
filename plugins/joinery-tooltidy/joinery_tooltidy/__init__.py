"""joinery-tooltidy: Tool Tidy as a Joinery task-domain plugin (see the distribution's README).

The domain's top level: ``plugin`` (``TidyDomain``, ``TidyCellTask``, the episode, the
``joinery.domains`` hook), ``settings`` (the task file's keys), ``scene`` (held-out
instances, seeded poses, pockets: pure functions of the settings and the seed) with its
plane ``geometry``, ``observing`` (the episode's observer: the fine state from the belief
and the robot's senses), ``rounds`` (the tree node ``until_goal``) and the tree ``tree.yaml``.

Sub-packages, each importing only those before it and the top level's ``settings``, ``scene``
and ``geometry`` (checked by ``lint-imports``):

- ``planning``: the planner's world (``model``), ``fluents``, ``transitions`` and the
  ``TaskDomain`` (``task``), with the ASP programs ``abstract.lp``, ``coarse.lp`` and
  ``fine.lp`` (coarse and fine extend the general robot domain);
- ``cell``: the simulated cell (``world``: ``TidyWorld``, ``board``, ``person``), ``faults``,
  ``reach`` (the poses the arm goes to, tried at load) and ``stowing`` (the one rule for
  "stowed");
- ``perception``: the wrist camera's views (``sensing``), views to perceived tools
  (``perceiving``) and what the agent knows from them (``belief``);
- ``skills``: the skills (the ``joinery.skills`` hook) and the ``context`` they run in.
"""
