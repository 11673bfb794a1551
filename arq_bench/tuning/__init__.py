"""Gains for the prototype's own body: linearized loop models, a stated design method, margin checks.

:mod:`.loops` models each loop of the flight path (rate PID, attitude P, position PD; motor lag,
sampling, delays and filters) as python-control transfer functions and measures its margins;
:mod:`.design` designs the gains for a prototype; :mod:`.check` refuses a spec whose loops are
unstable or below the minimum margins (every command that flies a prototype calls it).
"""

from .check import MINIMUM, LoopMargins, check_loops, loop_report
from .design import DESIGN_TARGET, design_gains
from .loops import Gains, LoopModel

__all__ = ["DESIGN_TARGET", "MINIMUM", "Gains", "LoopMargins", "LoopModel", "check_loops", "design_gains",
           "loop_report"]
