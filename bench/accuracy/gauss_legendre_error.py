#!/usr/bin/env python3
"""Relative error of N-point Gauss-Legendre on one linear piece's weights (segment_weights.h).

front = int_0^1 (1-u) sigma(u) T(u) du and back = int_0^1 u sigma(u) T(u) du, with optical
depths a, b at the ends, are computed at 40 digits (mpmath) and by the N-point rule; the table
gives, per depth D, the worst relative error over (a, b) pairs with max(a, b) = D. It is what
the depth tiers of segmentWeights are chosen from. Run: /usr/bin/python3 (Debian's, with
python3-mpmath and python3-numpy) bench/accuracy/gauss_legendre_error.py
"""
import mpmath as mp
import numpy as np

mp.mp.dps = 40


def exact(a, b):
    d = b - a
    t = lambda u: mp.e ** (-(a * u + d * u * u / 2))
    front = mp.quad(lambda u: (1 - u) * (a + d * u) * t(u), [0, 1])
    back = mp.quad(lambda u: u * (a + d * u) * t(u), [0, 1])
    return front, back


def gauss(n, a, b):
    x, w = np.polynomial.legendre.leggauss(n)
    d = b - a
    front = back = mp.mpf(0)
    for xi, wi in zip(x, w):
        u, ww = (mp.mpf(xi) + 1) / 2, mp.mpf(wi) / 2
        p = (a + d * u) * mp.e ** (-(a + d * u / 2) * u)
        front += ww * (1 - u) * p
        back += ww * u * p
    return front, back


NODES = (4, 5, 6, 8)
print("| depth D | " + " | ".join("GL%d" % n for n in NODES) + " |")
print("|---" * (len(NODES) + 1) + "|")
for depth in (1e-3, 1e-2, 0.05, 0.1, 0.3, 1.0):
    worst = {n: 0.0 for n in NODES}
    for fa, fb in ((1, 1), (0, 1), (1, 0), (0.5, 1), (1, 1 / 3), (0, 0.7)):
        a, b = mp.mpf(fa * depth), mp.mpf(fb * depth)
        ref = exact(a, b)
        for n in NODES:
            for e, g in zip(ref, gauss(n, a, b)):
                if e > 0:
                    worst[n] = max(worst[n], float(abs(g - e) / e))
    print("| %g | " % depth + " | ".join("%.1e" % worst[n] for n in NODES) + " |")
