#!/usr/bin/env python3
"""The coefficients of the AVX-512 log2 in study/fast_log2.h, and how they were found.

That log2 reduces x to log2(1 + r) with |r| <= 1/33 (16 table cells over the mantissa) and
evaluates log2(1 + r) as r * p(r). p is the minimax polynomial of log2(1 + r) / r on that
interval: the Remez exchange algorithm (E. Ya. Remez, 1934; e.g. Cheney, "Introduction to
Approximation Theory", ch. 3), run in 60-digit decimal arithmetic with the standard library only.

    python3 study/log2_minimax.py [DEGREE]     (default 7, the one fast_log2.h uses)

prints the equioscillation error, the error it gives on r p(r), and the coefficients p0 .. pD as
the doubles nearest to them (each printed so that it reads back as the same double).
"""
import math
import sys
from decimal import Decimal, getcontext

getcontext().prec = 60
LN2 = Decimal(2).ln()
HALF_WIDTH = Decimal(1) / 33 * (1 + Decimal("1e-6"))  # |r| <= 1/33, and RN(1/c)'s rounding


def target(r):
    """log2(1 + r) / r, continued at 0."""
    return 1 / LN2 if r == 0 else (1 + r).ln() / LN2 / r


def evaluate(coeffs, r):
    acc = Decimal(0)
    for c in reversed(coeffs):
        acc = acc * r + c
    return acc


def solve(rows, rhs):
    """Gaussian elimination with partial pivoting."""
    n = len(rhs)
    m = [row[:] + [rhs[i]] for i, row in enumerate(rows)]
    for col in range(n):
        pivot = max(range(col, n), key=lambda i: abs(m[i][col]))
        m[col], m[pivot] = m[pivot], m[col]
        for i in range(n):
            if i != col:
                f = m[i][col] / m[col][col]
                for j in range(col, n + 1):
                    m[i][j] -= f * m[col][j]
    return [m[i][n] / m[i][i] for i in range(n)]


def remez(degree, h, iterations=30, grid_points=1200):
    n = degree + 1
    # Chebyshev extrema as the first reference.
    ref = [h * Decimal(math.cos(math.pi * (n - i) / n)) for i in range(n + 1)]
    grid = [-h + 2 * h * Decimal(i) / grid_points for i in range(grid_points + 1)]
    coeffs, worst = None, None
    for _ in range(iterations):
        rows = [[(x**k if k else Decimal(1)) for k in range(n)] + [Decimal((-1) ** i)] for i, x in enumerate(ref)]
        solution = solve(rows, [target(x) for x in ref])
        coeffs = solution[:n]
        err = [target(x) - evaluate(coeffs, x) for x in grid]
        worst = max(abs(e) for e in err)
        # The new reference: the largest error of each run of one sign, n + 1 of them.
        extrema = [0] + [i for i in range(1, grid_points) if (err[i] - err[i - 1]) * (err[i + 1] - err[i]) <= 0]
        extrema.append(grid_points)
        points = []
        for i in extrema:
            if points and (err[i] > 0) == (err[points[-1]] > 0):
                if abs(err[i]) > abs(err[points[-1]]):
                    points[-1] = i
            else:
                points.append(i)
        while len(points) > n + 1:
            points.pop(0 if abs(err[points[0]]) < abs(err[points[-1]]) else -1)
        if len(points) < n + 1:
            break
        ref = [grid[i] for i in points]
    return coeffs, worst


def main():
    degree = int(sys.argv[1]) if len(sys.argv) > 1 else 7
    coeffs, worst = remez(degree, HALF_WIDTH)
    print(f"degree {degree} on |r| <= 1/33: max |p - log2(1+r)/r| = {float(worst):.3g}, "
          f"on r p(r): {float(worst * HALF_WIDTH):.3g}")
    for k, c in enumerate(coeffs):
        print(f"p{k} = {float(c)!r}")


if __name__ == "__main__":
    main()
