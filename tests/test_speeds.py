"""The one speed-range parser (jaxgear.speeds), used by every command and the study spec:
grids, lists, spans and single speeds, and the messages for each way of getting one wrong."""

import numpy as np
import pytest

from jaxgear import ParameterError
from jaxgear.speeds import GRID_TOLERANCE, MAX_SPEEDS, parse_rpm, parse_span, parse_speed


@pytest.mark.parametrize("text, want", [
    ("4000:4200:100", [4000.0, 4100.0, 4200.0]),
    ("5000", [5000.0]),
    (" 5000, 6000, ", [5000.0, 6000.0]),
    ("0.1:0.3:0.1", [0.1, 0.2, 0.3]),                  # 0.2 / 0.1 = 1.9999999999999998 steps
    ("4000:4000:100", [4000.0]),
    ("4000:20000:100", 4000.0 + 100.0 * np.arange(161)),   # the stop is included
    ([5000, 6000.5], [5000.0, 6000.5]),                # a TOML array
])
def test_parse_rpm(text, want):
    np.testing.assert_allclose(parse_rpm(text), want, rtol=1e-12)


@pytest.mark.parametrize("text, needles", [
    ("4000:4050:100", ["stop 4050", "4000 and 4100"]),   # a stop off the grid is not dropped silently
    ("4000:4250.5:100", ["4200 and 4300"]),
    ("4000:5000:0", ["step = 0 rev/min"]),
    ("4000:5000:-100", ["step = -100 rev/min"]),
    ("5000:4000:100", ["need start <= stop"]),
    ("", ["rpm is empty"]),
    (",", ["rpm is empty"]),
    ("abc", ["'abc' is not a number"]),
    ("4000:-1:5:3", ["start:stop:step"]),
    ("4000:abc:100", ["stop 'abc' is not a number"]),
    ("4000,fast", ["speed 'fast' is not a number"]),
    ("4000:nan:100", ["must be finite"]),
    ("4000:5000", ["start:stop:step"]),
    ("1:1e9:1", [f"at most {MAX_SPEEDS}"]),
    ("0:20000:100", ["must be > 0", "not > 0: 0"]),
    ("-100,200", ["must be > 0", "not > 0: -100"]),
    ("-4000:-2000:100", ["must be > 0", "-4000, -3900, ..., -2000 (21 speeds)"]),
    ("4000:1e6:1000", ["rpm[97] = 101000.0", "must be <="]),
    # results are stored ascending: a list out of order, or a speed twice, is refused
    ("3000,2000,2500", ["ascending", "2000 rev/min comes after 3000"]),
    ("2000,2500,2500", ["ascending", "2500 rev/min comes twice"]),
])
def test_parse_rpm_refuses(text, needles):
    with pytest.raises(ParameterError) as e:
        parse_rpm(text)
    msg = str(e.value)
    assert msg.startswith(f"--rpm {text!r}") or msg.startswith("--rpm:")
    for n in needles:
        assert n in msg, msg


def test_a_spec_file_names_its_key():
    with pytest.raises(ParameterError, match=r"^rpm '6000,5000': list the speeds ascending"):
        parse_rpm("6000,5000", "rpm")


def test_bad_speeds_are_named_not_listed():
    """Only the speeds that are wrong: 0:20000:100 has one bad speed among 201."""
    with pytest.raises(ParameterError) as e:
        parse_rpm("0:20000:100")
    assert "100," not in str(e.value) and "20000," not in str(e.value) and len(str(e.value)) < 250


def test_grid_tolerance_is_a_fraction_of_a_step():
    step = 100.0
    assert parse_rpm(f"4000:{4100 + 0.1 * GRID_TOLERANCE * step!r}:{step}").size == 2
    with pytest.raises(ParameterError, match="nearest grid stops"):
        parse_rpm(f"4000:{4100 + 1e3 * GRID_TOLERANCE * step!r}:{step}")


def test_spans_and_single_speeds():
    assert parse_span("7200:6900") == (7200.0, 6900.0)          # a continuation may run down
    assert parse_span("0.1:0.3", "--range", speed=False) == (0.1, 0.3)
    assert parse_span("-0.3:0.1", "--range", speed=False) == (-0.3, 0.1)
    assert parse_speed(" 7000 ") == 7000.0
    for text, needle in (("7000:7000", "range is empty"), ("1:2:3", "A:B"), ("0:100", "must be > 0"),
                         ("5000:2e5", "must be <="), ("x:100", "'x' is not a number")):
        with pytest.raises(ParameterError, match=needle):
            parse_span(text)
    with pytest.raises(ParameterError, match="need start < stop"):
        parse_span("2000:1000", ordered=True)
    for text, needle in (("", "empty"), ("abc", "not a number"), ("-5", "must be > 0"), ("inf", "finite")):
        with pytest.raises(ParameterError, match=needle):
            parse_speed(text)
