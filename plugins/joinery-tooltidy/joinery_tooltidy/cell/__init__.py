"""The simulated Tool Tidy cell: the pybullet world and what the task asks of it.

Public surface: ``world`` (``TidyWorld``: the Panda, the tools, the board and the person on
the ``Physics`` facade it owns), ``board`` (the shadow board as boxes), ``person`` (the
hand at the handover zone), ``faults`` (physical perturbations after a skill), ``reach``
(the poses the arm goes to and whether it reaches them) and ``stowing`` (the one rule
for "stowed").
"""
