"""joinery-tooltidy: Tool Tidy as a Joinery task-domain plugin (see the distribution's README).

Public surface: ``plugin`` (``TidyDomain``, ``TidyCellTask``, the ``joinery.domains`` hook),
``skills`` (the ``joinery.skills`` hook), ``settings`` (the task file's keys), ``scene``
(held-out instances, seeded poses, pockets), ``geometry``, ``model`` (places, fine
locations, the tools as observed), ``planning`` and ``transitions`` (the planners'
``TaskDomain``), ``fluents``; the cell: ``world`` (``TidyWorld``), ``board``, ``person``;
the agent: ``belief``, ``context``, ``reach`` (the poses the arm goes to, tried at load),
``stowing`` (the one rule for "stowed"), ``observing``, ``faults``, ``rounds`` (its tree
node ``until_goal``); its skills: ``moving``, ``looking``, ``picking`` (with ``grasps``),
``placing``; perception in the cell: ``sensing`` (the wrist camera's views) and
``perceiving`` (views to perceived tools). The ASP programs ``abstract.lp``, ``coarse.lp``,
``fine.lp`` and the tree ``tree.yaml`` lie beside these modules; coarse and fine extend the
general robot domain.
"""
