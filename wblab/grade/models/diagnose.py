"""Diagnoses a student can act on, for the Lab 1–3 graders: when a student's ``rotate``,
``key_points`` or ``f`` is wrong, what is wrong, in their terms, and never more than the numbers
support.

Two mechanisms (``diagnosis`` holds the shared parts): whole-model candidates, known wrong models
the student's outputs equal on every sample (``diagnose_kinematics``, ``diagnose_dynamics``), and
for the dynamics, single-term fits of each equation row's error (``term_fit`` over ``terms``).
An empty list means "no diagnosis": the check's own message then just says the error.
"""

from wblab.grade.models.diagnose_dynamics import diagnose_dynamics
from wblab.grade.models.diagnose_kinematics import diagnose_key_points, diagnose_rotation
from wblab.grade.models.diagnosis import Diagnosis

__all__ = ["Diagnosis", "diagnose_dynamics", "diagnose_key_points", "diagnose_rotation"]
