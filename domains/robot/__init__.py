"""The general manipulation robot domain, reusable by any task: ``coarse.lp``, ``fine.lp``.

Public surface: ``fluents`` (the domain's fluents as typed constructors and queries) and
``transitions`` (its actions as a transition system a task domain's own extends).
"""
