"""A new objective family: Shannon information with a quadratic failure-risk penalty.

    J = I_S - eta * R_fail ** 2

The penalty ``eta * R**2`` is >= 0 and never decreases in the risk on [0, 1], as the
registry's contract asks (:mod:`hazardval.model.objectives`). Against the linear
penalty of risk-penalized Shannon (``eta * R``) it forgives small risks (``R**2 << R``)
and weighs the large ones: a convex, risk-averse valuation of the same information.

Copy this file, change the name and the score, and pass it to the book's chapter
"Bring your own objective"::

    hazardval reproduce --only 08_your_objective -p '08_your_objective:objective_file=my.py' \
        -p '08_your_objective:objectives=["my_penalty(eta=3)"]'
"""

import hazardval
from hazardval.model.objectives import nonnegative

#: The labels the chapter studies by default.
LABELS = ("quadratic_penalty(eta=2)", "quadratic_penalty(eta=3)")


@hazardval.register("quadratic_penalty", information="shannon", parameters={"eta": nonnegative})
def quadratic_penalty(information, failure_risk, params):
    """Shannon information minus ``eta`` times the squared failure risk."""
    return information - params[0] * failure_risk * failure_risk
