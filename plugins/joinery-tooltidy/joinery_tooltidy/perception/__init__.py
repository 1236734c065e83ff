"""What Tool Tidy's robot perceives of the cell, and what it knows from that.

Public surface: ``sensing`` (``capture``: the wrist camera's noisy D415 view of the cell),
``perceiving`` (``Perceiver``: views to perceived tools, matched to the board's inventory)
and ``belief`` (``Belief``: what the agent knows from its own observations).
"""
