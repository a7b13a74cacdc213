"""Building blocks of the sliding-mode laws: ``sig`` powers and the RBF network."""
from __future__ import annotations

from math import copysign, exp, sqrt
from typing import List, Sequence, Tuple


def sig(x: float, r: float) -> float:
    """``sig(x)^r = |x|^r sign(x)`` (paper, after eq. 12); continuous for r > 0."""
    return copysign(abs(x) ** r, x) if x != 0.0 else 0.0


def norm2(a: float, b: float) -> float:
    """Euclidean norm of a 2-vector."""
    return sqrt(a * a + b * b)


class RbfNetwork:
    """Gaussian RBF layer ``phi_j(x) = exp(-||x - c_j||^2 / (2 b^2))`` (typo 6 fixed).

    Node j (0-based) has the centre ``c0 + j dc`` in every input dimension and the
    common width b. Defaults (MODEL-NOTES): 7 nodes, ``c0 = -1.5``, ``dc = 0.5``,
    ``b = 10``, input ``[q1, q2, q1', q2']``.
    """

    def __init__(self, nodes: int = 7, c0: float = -1.5, dc: float = 0.5, b: float = 10.0) -> None:
        if nodes < 1 or b <= 0.0:
            raise ValueError(f"RBF network needs nodes >= 1 and b > 0 (got {nodes}, {b})")
        self.centres: Tuple[float, ...] = tuple(c0 + j * dc for j in range(nodes))
        self.inv_2b2 = 1.0 / (2.0 * b * b)

    def __call__(self, x: Sequence[float]) -> List[float]:
        # Every centre is the same in all dimensions, so
        # ||x - c||^2 = sum x_i^2 - 2 c sum x_i + n c^2: two sums serve all nodes.
        s1 = sum(x)
        s2 = sum(xi * xi for xi in x)
        n, k = len(x), self.inv_2b2
        return [exp(-(s2 - 2.0 * c * s1 + n * c * c) * k) for c in self.centres]
