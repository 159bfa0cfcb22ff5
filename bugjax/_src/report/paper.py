"""The paper's published numbers (McGuire et al. 2019, section 5 and Appendix D), as data.

Tables are copied from Appendix D. Their captions and the Appendix D text disagree on
numbering (the text calls D.2 the success-rate table and D.4 the logistic one); we follow the
captions, which match the values: D.2 = trajectory length, D.3 = success rate, even tables
D.4-D.10 = linear regression of the length, odd tables D.5-D.11 = logistic regression of
success. The figures themselves are images we do not have, so success rates come only from
what the text states ("about 60 %", "around 90 %", ...).

Scale notes, read from the values: the logistic tables' intercepts (Com 0.587, Com1 0.800,
...) match the stated success probabilities at zero noise, not log-odds, so the paper's
"intercept" and "slope" there read as probability and dP/dx; bugjax shows the fitted
probability at zero noise and the average marginal effect beside them. The p_FP slopes
(D.6/D.7) only make sense with p_FP in percent (0-2.5), as the text writes it ("0.5 %"), so
the FP regressions here use 100 * p_FP.
"""

from __future__ import annotations

from dataclasses import dataclass

from bugjax._src.control.registry import NAMES  # noqa: F401  (report names, read as paper.NAMES)
from bugjax._src.sweep.config import NOISE_AXES  # noqa: F401  (the axes a study varies, one at a time)

BUG_ALGORITHMS = ("com", "com1", "bug2", "alg1", "alg2")  # the five compared in Appendix D
STUDY_ALGORITHMS = ("wf", *BUG_ALGORITHMS)  # the six the study ran; an odometry study of others is a zoo
ANGLE_BUGS = ("com", "com1", "alg2")  # leave toward the target whenever free (section 5.2)
MLINE_BUGS = ("bug2", "alg1")  # leave only on the M-line



@dataclass(frozen=True)
class Study:
    """One noise axis of the paper: its figure, tables and the unit its regressions use."""

    key: str
    axis: str
    figure: str
    title: str
    label: str  # x-axis label
    levels: tuple[float, ...]  # the paper's levels
    algorithms: tuple[str, ...]
    length_table: str
    success_table: str
    regression_scale: float = 1.0  # x used in the regressions = scale * noise value


STUDIES = {
    "odometry": Study(
        "odometry", "odometry_sigma", "Fig. 11", "Odometry drift", "odometry noise sigma (m per tick)",
        (0.0, 0.05, 0.10, 0.15, 0.20), BUG_ALGORITHMS, "D.4", "D.5",
    ),
    "false_positive": Study(
        "false_positive", "p_fp", "Fig. 13(a,b)", "False-positive hit-point recognition",
        "p(FP) per tick (%)", (0.0, 0.005, 0.01, 0.015, 0.02, 0.025), ("alg1", "alg2"), "D.6", "D.7",
        regression_scale=100.0,
    ),
    "false_negative": Study(
        "false_negative", "p_fn", "Fig. 13(c,d)", "False-negative hit-point recognition",
        "p(FN) per encounter", (0.0, 0.2, 0.4, 0.6, 0.8, 1.0), ("alg1", "alg2"), "D.8", "D.9",
    ),
    "distance": Study(
        "distance", "distance_sigma", "Fig. 14", "Distance-to-target noise", "distance noise sigma (m)",
        (0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0), ("com1", "alg2"), "D.10", "D.11",
    ),
}

# Tables D.2 (trajectory length) and D.3 (success rate) at sigma = 0: 1 = same distribution.
BOOTSTRAP_ORDER = ("com", "com1", "bug2", "alg1", "alg2")
# Each row of the paper's matrix in BOOTSTRAP_ORDER, written as its digits.
BOOTSTRAP = {name: tuple(tuple(int(c) for c in row) for row in rows.split()) for name, rows in {
    "D.2": "11001 11001 00110 00110 11001",
    "D.3": "10000 01110 01110 01110 00001",
}.items()}
BOOTSTRAP_METRIC = {"D.2": "normalised_length", "D.3": "success"}


@dataclass(frozen=True)
class PaperFit:
    slope: float
    intercept: float
    r2: float


def _table(algorithms, slope, intercept, r2):
    return {a: PaperFit(s, i, r) for a, s, i, r in zip(algorithms, slope, intercept, r2)}


REGRESSIONS = {
    "D.4": _table(BUG_ALGORITHMS, (8.081, 13.642, 13.561, 11.857, 12.523),
                  (2.752, 2.724, 3.152, 3.522, 2.654), (0.076, 0.189, 0.217, 0.173, 0.161)),
    "D.5": _table(BUG_ALGORITHMS, (-1.240, -3.100, -3.860, -3.480, -3.110),
                  (0.587, 0.800, 0.779, 0.706, 0.847), (0.035, 0.189, 0.343, 0.323, 0.198)),
    "D.6": _table(("alg1", "alg2"), (0.5472, 0.1722), (2.4302, 1.8843), (0.0112, 0.0020)),
    "D.7": _table(("alg1", "alg2"), (-0.1443, -0.0014), (0.9105, 0.9418), (0.4652, 0.7773)),
    "D.8": _table(("alg1", "alg2"), (0.1873, 1.0584), (3.2478, 2.2733), (0.0000, 0.0006)),
    "D.9": _table(("alg1", "alg2"), (0.0577, 0.1010), (0.8018, 0.9192), (0.3668, 0.7171)),
    "D.10": _table(("com1", "alg2"), (0.0501, -0.0075), (2.5783, 2.4204), (0.0019, 0.0001)),
    "D.11": _table(("com1", "alg2"), (-0.0557, -0.0225), (0.8682, 0.9283), (0.2412, 0.5583)),
}

# Success rates the text states, (study, level, algorithm) -> (fraction, where it says so).
STATED_SUCCESS = {
    ("odometry", 0.0, "wf"): (0.0, "5.1: WF is not able to complete the experiment at all"),
    ("odometry", 0.0, "com"): (0.60, "5.1: Com reaches the goal about 60 % of the time"),
    ("odometry", 0.0, "com1"): (0.90, "5.1: Com1, Bug2, Alg1 and 2 around 90 %"),
    ("odometry", 0.0, "bug2"): (0.90, "5.1: Com1, Bug2, Alg1 and 2 around 90 %"),
    ("odometry", 0.0, "alg1"): (0.90, "5.1: Com1, Bug2, Alg1 and 2 around 90 %"),
    ("odometry", 0.0, "alg2"): (0.90, "5.1: Com1, Bug2, Alg1 and 2 around 90 %"),
    ("odometry", 0.20, "com"): (0.40, "6.2: Com's success rate still drops to 40 %"),
    ("distance", 6.0, "com1"): (0.60, "5.4: Com1 drops to around 60 percent at sigma = 6 m"),
}
ABOUT = 0.10  # "about"/"around" X %: within 10 percentage points
SIMILAR = 0.05  # "similar, if not lower" / "does not decrease further": within 5 points
