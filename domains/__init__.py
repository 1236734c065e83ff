"""What is planned about: the task domains and the ASP programs they share.

Public surface: ``api`` (what a domain hands the executive), ``base`` and ``episode`` (the
defaults of a ``Domain`` and an ``Episode``), ``nodes`` (tree node types a domain adds),
``registry`` (domains by name, from the ``joinery.domains`` entry points), ``robot`` (the
general robot domain's fluents and transitions), ``beams`` (the beam assembly), and the
shared programs below, which a task domain extends with its own ``.lp`` files:
``COARSE = (*ROBOT_COARSE, HERE / "coarse.lp")``.
"""

from __future__ import annotations

from pathlib import Path

from joinery.layout import refuse_bare_import

refuse_bare_import(__name__)

PROGRAMS = Path(__file__).resolve().parent
INCREMENTAL = PROGRAMS / "core" / "incremental.lp"
"""The incremental planning frame every layer loads first."""
ROBOT_COARSE = (INCREMENTAL, PROGRAMS / "robot" / "coarse.lp")
"""The frame and the general robot domain, coarse (thesis Appendix A)."""
ROBOT_FINE = (INCREMENTAL, PROGRAMS / "robot" / "fine.lp")
"""The frame and the general robot domain's refinement."""
