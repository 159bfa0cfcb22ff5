"""Rev2 (Horiuchi and Noborio 2001, paper section 2.1): Alg2 with alternating local directions.

Alg2's leave rule, corner manoeuvre and test order, with Rev1's direction rule
(``rev1.alternating``): alternate at each new hit point, remember the direction used at each
stored hit point, take the reverse of the remembered one at a stored hit point.
"""

from bugjax._src.control.algorithms import alg2
from bugjax._src.control.algorithms.rev1 import alternating
from bugjax._src.control.spec import AlgorithmSpec

SPEC = AlgorithmSpec(name="rev2", label="Rev2", color="#17becf", leave=alg2.leave, leave_arc=alg2.leave_arc,
                     memory=True, facing_wins=True,
                     description="Alg2 alternating the local direction at each new hit point",
                     **alternating("rev2"))
