"""Controllers that obey SPEC.md's contract: ``Controller(params, ts)`` and
``update(t, state, ref) -> (u_left, u_right)`` in PWM. wblab's own and students' alike."""
