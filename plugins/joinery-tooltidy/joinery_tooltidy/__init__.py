"""joinery-tooltidy: Tool Tidy as a Joinery task-domain plugin (task files, planning, the simulated cell).

Public surface: ``plugin`` (``TidyDomain``, the ``joinery.domains`` hook), ``settings``
(the task file's keys, ``TidySettings``), ``scene`` (held-out instances, seeded tool
poses, the shadow board's pockets), ``geometry`` (convex outlines), ``model`` (places,
fine locations and the tools as observed), ``planning`` (``TidyPlanning``, the planners'
``TaskDomain``), ``transitions`` (its transition systems), ``fluents``,
and the simulated cell: ``world`` (``TidyWorld``), ``board`` (the tray's boxes) and
``person`` (the person's hand). The ASP
programs ``abstract.lp``, ``coarse.lp`` and ``fine.lp`` lie beside these modules; coarse
and fine extend the general robot domain.
"""
