"""Grading a class: rubrics, checks, the sandbox that runs untrusted student controllers, reports.
Everything that decides a grade lives here, on the trusted side of ``wblab.grade.sandbox``."""
