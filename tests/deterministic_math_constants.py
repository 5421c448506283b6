#!/usr/bin/env python3
"""Prints the constants of hal/support/deterministic_math.cpp, each a correctly rounded double (hex),
computed with mpmath at 1400 bits: pi/2 in 33-bit parts, the bits of 2/pi for Payne-Hanek,
atan(k/8) in two parts, ln 2 split for exact k * ln2_hi, and the Taylor coefficients.
Run it to check the source's literals: python3 tests/deterministic_math_constants.py"""
from mpmath import mp, mpf, pi, atan, log, sqrt, floor, ldexp, factorial

mp.prec = 1400


def hexd(v):
    return float(v).hex()


def truncate_bits(v, bits):
    """v truncated toward zero to `bits` significant bits."""
    m, e = mp.frexp(v)
    return ldexp(floor(ldexp(m, bits)), e - bits)


def parts(v, bits, n):
    out, rest = [], v
    for _ in range(n - 1):
        p = truncate_bits(rest, bits)
        out.append(p)
        rest -= p
    out.append(mpf(float(rest)))
    return out, rest - out[-1]


half_pi_parts, residual = parts(pi / 2, 33, 4)
print("pi/2 in 33-bit parts:", [hexd(p) for p in half_pi_parts], "residual", float(residual))
for name, v in (("pi", pi), ("pi/2", pi / 2)):
    hi = mpf(float(v))
    print(name, "hi lo", hexd(hi), hexd(v - hi))
print("pi/4", hexd(pi / 4), "3pi/4", hexd(3 * pi / 4), "2/pi", hexd(2 / pi))
for k in range(1, 9):
    a = atan(mpf(k) / 8)
    hi = mpf(float(a))
    print("atan(%d/8)" % k, hexd(hi), hexd(a - hi))
ln2_hi = truncate_bits(log(2), 42)
print("ln2 hi lo", hexd(ln2_hi), hexd(log(2) - ln2_hi), "1/ln2", hexd(1 / log(2)))
print("sqrt2", hexd(sqrt(2)), "ln(largest double)", hexd(log(mpf(2) ** 1024 * (1 - mpf(2) ** -53))),
      "ln(2^-1075)", hexd(log(mpf(2) ** -1075)))
bits = int(floor(ldexp(2 / pi, 64 * 19)))
words = [0] + [(bits >> (64 * (18 - i))) & ((1 << 64) - 1) for i in range(19)]
print("2/pi bits, a zero word first:", ", ".join("0x%016xull" % w for w in words))
print("sin (-1)^k/(2k+1)!, k=1..9:", ", ".join(hexd(mpf(-1) ** k / factorial(2 * k + 1)) for k in range(1, 10)))
print("cos (-1)^k/(2k)!, k=2..9:", ", ".join(hexd(mpf(-1) ** k / factorial(2 * k)) for k in range(2, 10)))
print("atan (-1)^k/(2k+1), k=1..8:", ", ".join(hexd(mpf(-1) ** k / (2 * k + 1)) for k in range(1, 9)))
print("log 2/(2k+1), k=1..10:", ", ".join(hexd(mpf(2) / (2 * k + 1)) for k in range(1, 11)))
print("exp 1/k!, k=2..13:", ", ".join(hexd(1 / factorial(k)) for k in range(2, 14)))
