"""The general manipulation robot domain, reusable by any task: ``coarse.lp``, ``fine.lp``.

Public surface: ``fluents`` (the domain's fluents as typed constructors and queries).
"""
