"""Graders for what labs 1–4 ask a student to build: the drawing's rotation and key points
(Lab 1, ``kinematics.py``), the simplified and full equations of motion (Labs 2–3,
``dynamics.py``) and the linearized design models (Lab 4, ``answers.toml``)."""
