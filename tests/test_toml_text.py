"""What wblab writes as TOML reads back through tomllib to the very values it wrote."""

import math
import tomllib

from hypothesis import given
from hypothesis import strategies as st

from wblab.toml_text import toml_string, toml_value

# TOML files are UTF-8: a lone surrogate cannot be written to one at all.
_TEXT = st.text(st.characters(exclude_categories=("Cs",)))


@given(_TEXT)
def test_every_string_round_trips(s):
    assert tomllib.loads(f"k = {toml_string(s)}\n")["k"] == s


@given(st.lists(st.one_of(st.floats(), st.integers(-2**53, 2**53), st.booleans(), _TEXT), max_size=6))
def test_lists_of_values_round_trip(values):
    back = tomllib.loads(f"k = {toml_value(values)}\n")["k"]
    assert len(back) == len(values)
    for b, v in zip(back, values):
        if isinstance(v, float) and math.isnan(v):
            assert math.isnan(b)
        else:
            assert b == v and type(b) is (float if type(v) is int else type(v))
