"""Tool Tidy for the planners: the task's places, locations and tools as observed, and its three layers.

Public surface: ``model`` (``TidyModel``, ``Observation``, ``ObservedTool``, the places and
the pose constants), ``fluents`` (Tool Tidy's own fluents), ``transitions`` (the transition
systems in plain Python) and ``task`` (``TidyPlanning``: the planners' ``TaskDomain``). The
ASP programs ``abstract.lp``, ``coarse.lp`` and ``fine.lp`` lie beside them.
"""
