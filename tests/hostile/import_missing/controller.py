import wblab_answers_from_the_future  # noqa: F401
