"""wblab: lab tool and autograder for the BYU whirlybird feedback-control course.

The library is importable without the heavy scientific stack; each module imports what it uses.
"""

__version__ = "0.1.0"
