"""Hock–Schittkowski problems for adjconf.optimize.minimize, from the published statements.

W. Hock, K. Schittkowski, *Test Examples for Nonlinear Programming Codes*,
Lecture Notes in Economics and Mathematical Systems 187, Springer 1981
(problem numbers, starting points, bounds, optimal f* and x* as printed
there). Each problem is written once over a math namespace ``m`` (numpy, or
casadi for exact derivatives and for IPOPT in benches/bench_minimize_hs.py):

    f(x, m) -> objective;  eq(x, m) -> [c_i(x) == 0];  ineq(x, m) -> [c_j(x) >= 0]

These are problems the Rust suite (tests/rust/hock_schittkowski.rs) does not
have, chosen for what they exercise: indefinite Hessians (HS041, HS106,
HS054, HS081), bad scaling and a flat start (HS025, HS054), two-sided
nonlinear constraints (HS083, HS104), and larger n (HS113).
"""

import math

INF = math.inf
S3 = math.sqrt(3.0)


class Hs:
    def __init__(self, name, n, f, x0, f_star, x_star=None, eq=None, ineq=None, lo=None, hi=None, x_tol=1e-3):
        self.name = name
        self.n = n
        self.f = f
        self.eq = eq or (lambda x, m: [])
        self.ineq = ineq or (lambda x, m: [])
        self.x0 = [float(v) for v in x0]
        self.lo = [(-INF if v is None else float(v)) for v in (lo or [None] * n)]
        self.hi = [(INF if v is None else float(v)) for v in (hi or [None] * n)]
        self.f_star = f_star
        self.x_star = x_star
        self.x_tol = x_tol


def _hs016():
    return Hs("hs016", 2, lambda x, m: 100 * (x[1] - x[0] ** 2) ** 2 + (1 - x[0]) ** 2, [-2, 1], 0.25, [0.5, 0.25],
              ineq=lambda x, m: [x[0] + x[1] ** 2, x[0] ** 2 + x[1]], lo=[-0.5, None], hi=[0.5, 1])


def _hs018():
    return Hs("hs018", 2, lambda x, m: 0.01 * x[0] ** 2 + x[1] ** 2, [2, 2], 5.0, [math.sqrt(250), math.sqrt(2.5)],
              ineq=lambda x, m: [x[0] * x[1] - 25, x[0] ** 2 + x[1] ** 2 - 25], lo=[2, 0], hi=[50, 50])


def _hs019():
    return Hs("hs019", 2, lambda x, m: (x[0] - 10) ** 3 + (x[1] - 20) ** 3, [20.1, 5.84], -6961.81381,
              [14.095, 0.84296079],
              ineq=lambda x, m: [(x[0] - 5) ** 2 + (x[1] - 5) ** 2 - 100, -(x[1] - 5) ** 2 - (x[0] - 6) ** 2 + 82.81],
              lo=[13, 0], hi=[100, 100])


def _hs024():
    return Hs("hs024", 2, lambda x, m: ((x[0] - 3) ** 2 - 9) * x[1] ** 3 / (27 * S3), [1, 0.5], -1.0, [3, S3],
              ineq=lambda x, m: [x[0] / S3 - x[1], x[0] + S3 * x[1], -x[0] - S3 * x[1] + 6], lo=[0, 0])


def _hs025():
    def f(x, m):
        total = 0
        for i in range(1, 100):
            u = 25 + (-50 * math.log(0.01 * i)) ** (2 / 3)
            total = total + (-0.01 * i + m.exp(-((u - x[1]) ** x[2]) / x[0])) ** 2
        return total

    return Hs("hs025", 3, f, [100, 12.5, 3], 0.0, [50, 25, 1.5], lo=[0.1, 0, 0], hi=[100, 25.6, 5], x_tol=1e-2)


def _hs030():
    return Hs("hs030", 3, lambda x, m: x[0] ** 2 + x[1] ** 2 + x[2] ** 2, [1, 1, 1], 1.0, [1, 0, 0],
              ineq=lambda x, m: [x[0] ** 2 + x[1] ** 2 - 1], lo=[1, -10, -10], hi=[10, 10, 10])


def _hs031():
    return Hs("hs031", 3, lambda x, m: 9 * x[0] ** 2 + x[1] ** 2 + 9 * x[2] ** 2, [1, 1, 1], 6.0,
              [1 / S3, S3, 0], ineq=lambda x, m: [x[0] * x[1] - 1], lo=[-10, 1, -10], hi=[10, 10, 1])


def _hs033():
    r2 = math.sqrt(2)
    return Hs("hs033", 3, lambda x, m: (x[0] - 1) * (x[0] - 2) * (x[0] - 3) + x[2], [0, 0, 3], r2 - 6, [0, r2, r2],
              ineq=lambda x, m: [x[2] ** 2 - x[0] ** 2 - x[1] ** 2, x[0] ** 2 + x[1] ** 2 + x[2] ** 2 - 4],
              lo=[0, 0, 0], hi=[None, None, 5])


def _hs034():
    return Hs("hs034", 3, lambda x, m: -x[0], [0, 1.05, 2.9], -math.log(math.log(10)),
              [math.log(math.log(10)), math.log(10), 10],
              ineq=lambda x, m: [x[1] - m.exp(x[0]), x[2] - m.exp(x[1])], lo=[0, 0, 0], hi=[100, 100, 10])


def _hs036():
    return Hs("hs036", 3, lambda x, m: -x[0] * x[1] * x[2], [10, 10, 10], -3300.0, [20, 11, 15],
              ineq=lambda x, m: [72 - x[0] - 2 * x[1] - 2 * x[2]], lo=[0, 0, 0], hi=[20, 11, 42])


def _hs037():
    return Hs("hs037", 3, lambda x, m: -x[0] * x[1] * x[2], [10, 10, 10], -3456.0, [24, 12, 12],
              ineq=lambda x, m: [72 - x[0] - 2 * x[1] - 2 * x[2], x[0] + 2 * x[1] + 2 * x[2]],
              lo=[0, 0, 0], hi=[42, 42, 42])


def _hs041():
    return Hs("hs041", 4, lambda x, m: 2 - x[0] * x[1] * x[2], [2, 2, 2, 2], 52 / 27, [2 / 3, 1 / 3, 1 / 3, 2],
              eq=lambda x, m: [x[0] + 2 * x[1] + 2 * x[2] - x[3]], lo=[0, 0, 0, 0], hi=[1, 1, 1, 2])


def _hs045():
    return Hs("hs045", 5, lambda x, m: 2 - x[0] * x[1] * x[2] * x[3] * x[4] / 120, [2, 2, 2, 2, 2], 1.0,
              [1, 2, 3, 4, 5], lo=[0] * 5, hi=[1, 2, 3, 4, 5])


def _hs053():
    return Hs("hs053", 5,
              lambda x, m: (x[0] - x[1]) ** 2 + (x[1] + x[2] - 2) ** 2 + (x[3] - 1) ** 2 + (x[4] - 1) ** 2,
              [2, 2, 2, 2, 2], 176 / 43, [-33 / 43, 11 / 43, 27 / 43, -5 / 43, 11 / 43],
              eq=lambda x, m: [x[0] + 3 * x[1], x[2] + x[3] - 2 * x[4], x[1] - x[4]], lo=[-10] * 5, hi=[10] * 5)


def _hs054():
    def f(x, m):
        h = (((x[0] - 1e4) ** 2 / 6.4e7 + (x[0] - 1e4) * (x[1] - 1) / 2e4 + (x[1] - 1) ** 2) / 0.96
             + (x[2] - 2e6) ** 2 / 4.9e13 + (x[3] - 10) ** 2 / 2500 + (x[4] - 1e-3) ** 2 / 2.5e-3
             + (x[5] - 1e8) ** 2 / 2.5e17)
        return -m.exp(-h / 2)

    return Hs("hs054", 6, f, [6e3, 1.5, 4e6, 2, 3e-3, 5e7], -math.exp(-27 / 280),
              [91600 / 7, 79 / 70, 2e6, 10, 1e-3, 1e8], eq=lambda x, m: [x[0] + 4000 * x[1] - 1.76e4],
              lo=[0, -10, 0, 0, -1, 0], hi=[2e4, 10, 1e7, 20, 1, 2e8], x_tol=1e-2)


def _hs064():
    return Hs("hs064", 3,
              lambda x, m: 5 * x[0] + 50000 / x[0] + 20 * x[1] + 72000 / x[1] + 10 * x[2] + 144000 / x[2],
              [1, 1, 1], 6299.842428, [108.7347175, 85.12613942, 204.3247078],
              ineq=lambda x, m: [1 - 4 / x[0] - 32 / x[1] - 120 / x[2]], lo=[1e-5] * 3)


def _hs066():
    return Hs("hs066", 3, lambda x, m: 0.2 * x[2] - 0.8 * x[0], [0, 1.05, 2.9], 0.5181632741,
              [0.1841264879, 1.202167873, 3.327322322],
              ineq=lambda x, m: [x[1] - m.exp(x[0]), x[2] - m.exp(x[1])], lo=[0, 0, 0], hi=[100, 100, 10])


def _hs080_81(name, extra):
    def f(x, m):
        value = m.exp(x[0] * x[1] * x[2] * x[3] * x[4])
        return value - 0.5 * (x[0] ** 3 + x[1] ** 3 + 1) ** 2 if extra else value

    return Hs(name, 5, f, [-2, 2, 2, -1, -1], 0.0539498478,
              [-1.717143, 1.595709, 1.827247, -0.7636413, -0.7636450],
              eq=lambda x, m: [x[0] ** 2 + x[1] ** 2 + x[2] ** 2 + x[3] ** 2 + x[4] ** 2 - 10,
                               x[1] * x[2] - 5 * x[3] * x[4], x[0] ** 3 + x[1] ** 3 + 1],
              lo=[-2.3, -2.3, -3.2, -3.2, -3.2], hi=[2.3, 2.3, 3.2, 3.2, 3.2])


def _hs083():
    def ineq(x, m):
        a = 85.334407 + 0.0056858 * x[1] * x[4] + 0.0006262 * x[0] * x[3] - 0.0022053 * x[2] * x[4]
        b = 80.51249 + 0.0071317 * x[1] * x[4] + 0.0029955 * x[0] * x[1] + 0.0021813 * x[2] ** 2
        c = 9.300961 + 0.0047026 * x[2] * x[4] + 0.0012547 * x[0] * x[2] + 0.0019085 * x[2] * x[3]
        return [a, 92 - a, b - 90, 110 - b, c - 20, 25 - c]

    return Hs("hs083", 5,
              lambda x, m: 5.3578547 * x[2] ** 2 + 0.8356891 * x[0] * x[4] + 37.293239 * x[0] - 40792.141,
              [78, 33, 27, 27, 27], -30665.53867, [78, 33, 29.99526, 45, 36.77581], ineq=ineq,
              lo=[78, 33, 27, 27, 27], hi=[102, 45, 45, 45, 45])


def _hs104():
    def f(x, m):
        return 0.4 * x[0] ** 0.67 * x[6] ** -0.67 + 0.4 * x[1] ** 0.67 * x[7] ** -0.67 + 10 - x[0] - x[1]

    def ineq(x, m):
        fx = f(x, m)
        return [
            1 - 0.0588 * x[4] * x[6] - 0.1 * x[0],
            1 - 0.0588 * x[5] * x[7] - 0.1 * x[0] - 0.1 * x[1],
            1 - 4 * x[2] / x[4] - 2 / (x[2] ** 0.71 * x[4]) - 0.0588 * x[6] / x[2] ** 1.3,
            1 - 4 * x[3] / x[5] - 2 / (x[3] ** 0.71 * x[5]) - 0.0588 * x[7] / x[3] ** 1.3,
            fx - 0.1,
            4.2 - fx,
        ]

    return Hs("hs104", 8, f, [6, 3, 0.4, 0.2, 6, 6, 1, 0.5], 3.9511634396,
              [6.465114, 2.232709, 0.6673975, 0.5957564, 5.932676, 5.527235, 1.013322, 0.4006682],
              ineq=ineq, lo=[0.1] * 8, hi=[10] * 8)


def _hs106():
    # f* and x* as refined by Schittkowski (More Test Examples, 1987); the
    # 1981 book printed 7049.330923 from a less accurate solution.
    def ineq(x, m):
        return [
            1 - 0.0025 * (x[3] + x[5]),
            1 - 0.0025 * (x[4] + x[6] - x[3]),
            1 - 0.01 * (x[7] - x[4]),
            x[0] * x[5] - 833.33252 * x[3] - 100 * x[0] + 83333.333,
            x[1] * x[6] - 1250 * x[4] - x[1] * x[3] + 1250 * x[3],
            x[2] * x[7] - 1250000 - x[2] * x[4] + 2500 * x[4],
        ]

    return Hs("hs106", 8, lambda x, m: x[0] + x[1] + x[2], [5000, 5000, 5000, 200, 350, 150, 225, 425], 7049.24802,
              [579.30668, 1359.9707, 5109.9707, 182.01769, 295.60117, 217.98231, 286.41652, 395.60117], ineq=ineq,
              lo=[100, 1000, 1000, 10, 10, 10, 10, 10], hi=[10000, 10000, 10000, 1000, 1000, 1000, 1000, 1000],
              x_tol=1e-2)


def _hs113():
    def f(x, m):
        return (x[0] ** 2 + x[1] ** 2 + x[0] * x[1] - 14 * x[0] - 16 * x[1] + (x[2] - 10) ** 2
                + 4 * (x[3] - 5) ** 2 + (x[4] - 3) ** 2 + 2 * (x[5] - 1) ** 2 + 5 * x[6] ** 2
                + 7 * (x[7] - 11) ** 2 + 2 * (x[8] - 10) ** 2 + (x[9] - 7) ** 2 + 45)

    def ineq(x, m):
        return [
            105 - 4 * x[0] - 5 * x[1] + 3 * x[6] - 9 * x[7],
            -10 * x[0] + 8 * x[1] + 17 * x[6] - 2 * x[7],
            8 * x[0] - 2 * x[1] - 5 * x[8] + 2 * x[9] + 12,
            -3 * (x[0] - 2) ** 2 - 4 * (x[1] - 3) ** 2 - 2 * x[2] ** 2 + 7 * x[3] + 120,
            -5 * x[0] ** 2 - 8 * x[1] - (x[2] - 6) ** 2 + 2 * x[3] + 40,
            -x[0] ** 2 - 2 * (x[1] - 2) ** 2 + 2 * x[0] * x[1] - 14 * x[4] + 6 * x[5],
            -0.5 * (x[0] - 8) ** 2 - 2 * (x[1] - 4) ** 2 - 3 * x[4] ** 2 + x[5] + 30,
            3 * x[0] - 6 * x[1] - 12 * (x[8] - 8) ** 2 + 7 * x[9],
        ]

    return Hs("hs113", 10, f, [2, 3, 5, 5, 1, 2, 7, 3, 6, 10], 24.3062091,
              [2.171996, 2.363683, 8.773926, 5.095984, 0.9906548, 1.430574, 1.321644, 9.828726, 8.280092, 8.375927],
              ineq=ineq)


PROBLEMS = {
    p.name: p
    for p in [
        _hs016(), _hs018(), _hs019(), _hs024(), _hs025(), _hs030(), _hs031(), _hs033(), _hs034(), _hs036(),
        _hs037(), _hs041(), _hs045(), _hs053(), _hs054(), _hs064(), _hs066(), _hs080_81("hs080", False),
        _hs080_81("hs081", True), _hs083(), _hs104(), _hs106(), _hs113(),
    ]
}
