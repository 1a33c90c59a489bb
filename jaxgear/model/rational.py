"""Arithmetic on rational orders: the greatest common divisor of mesh and ripple orders,
which sets the fundamental frequency of a train (docs/model.md 8)."""

from __future__ import annotations

from fractions import Fraction
from math import gcd


def rational_gcd(fracs) -> Fraction:
    """GCD of rationals: the largest g with every f / g an integer."""
    den = 1
    for f in fracs:
        den = den * f.denominator // gcd(den, f.denominator)
    g = 0
    for f in fracs:
        g = gcd(g, int(f * den))
    return Fraction(g, den)
