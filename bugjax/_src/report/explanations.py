"""Why a finding of the paper is not reproduced: the diagnosis, finding by finding.

Each entry names the run it was made on, the numbers with their 95 % intervals (a cluster
bootstrap over arenas, ``precision.cluster_bootstrap``), the episodes replayed (arena seed, episode
seed, noise), the rule of the study's code that decides them (``knmcguire/bug_algorithms``, file and
line at the commit that made the paper's results: ``bc4fee7`` for Fig. 11, ``2d7ed26`` for the
recognition studies) and why the difference is kept. ``findings.evaluate`` attaches an entry to its
finding's verdict when that verdict is "not reproduced" or "seed-dependent"; the report prints it
under the findings table, and a failing finding without an entry is listed as undiagnosed. The
per-finding rows with the same evidence are ``experiments/results/study_code_diff.md``, "The
findings"; the measurements are ``experiments/results/study_h100_seeds3/README.md``.
"""

from __future__ import annotations

RUN = "study_h100_seeds3 (H100, code e5f4d5785588fdb7, 3 episode seeds per arena)"

EXPLANATIONS: dict[str, str] = {
    "deepest-dive": (
        f"Diagnosis on {RUN}: the two deepest dives 0 -> 0.05 are Alg1's and Bug2's, the M-line Bugs "
        "(pooled drops, points: Alg1 38.8 [33.7, 43.8], Bug2 33.7 [29.0, 38.5], Com1 27.8 [23.2, 32.3], "
        "Alg2 23.7 [19.0, 28.5]; Alg2's drop is 10.0 [3.8, 16.2] below Bug2's), in every seed. Bug2 and Alg1 "
        "leave a wall only on the M-line slope test of the odometry estimate (bug_2_controller.py line 115, "
        "window 0.1; alg_1_controller.py line 135, window 0.02; at bc4fee7 every position, range and bearing "
        "is the estimate's, as in bugjax: study_code_diff rows 18, 27), and a drift of N(0, 0.05) m per tick "
        "is 1 m after 400 ticks, far wider than either window. Alg2 and Com1 leave on the estimated range and "
        "a free front (alg_2_controller.py line 133, i_bug_controller.py line 113), which the drift bends "
        "less; Alg2's one extra rule, the reversal at a stored hit point, matches within a 0.5 m box. Arena 45 "
        "(episode seed 0; Bug2 replayed on the CPU at sigma 0 and 0.05, Alg2 succeeds at every level in "
        "about 440 ticks): both Bug2 runs hit at tick 297; at tick 370 the true pose is on the M-line where "
        "the noise-free run leaves, but the estimate is 1.76 m off (slope 1.49, outside the 0.1 window), "
        "so the drifted run follows on, leaves at tick 817 at the wrong place, hits again and times out. "
        "The rule acts as the study's would on the same estimate. No rule "
        "of the study's code makes Alg2 lean on the estimate more than Com1; the paper's ranking is read off "
        "its Fig. 11(a) curves (the text gives no numbers). Kept."),
    "com-best": (
        f"Diagnosis on {RUN}: Com is separably the best only at 0.2 (Com - Alg2 5.7 [1.0, 10.3], Com - Com1 "
        "6.3 [2.0, 10.8] points). At 0.1 (Com - Alg2 -1.8 [-7.3, 3.7], Com - Com1 1.0 [-3.8, 5.7]) and 0.15 "
        "(2.8 [-2.3, 8.0], 4.0 [-1.0, 9.2]) the three Angle-Bugs cannot be told apart at 200 arenas x 3 "
        "seeds, and Alg2 is a point or two above Com at 0.1 in every seed; Com is above both M-line Bugs "
        "everywhere (by 9.5-17.3 points, intervals clear of 0). The criterion (Com highest at every level) "
        "fails on a difference the data cannot resolve, not on a rule: Com's drift loss is the smallest "
        "(com-gradual, reproduced) and its start is 54.5 % (com-60, reproduced). Kept."),
    "worst-to-best": (
        f"Diagnosis on {RUN}: Com is the worst at sigma 0 (54.5 % against 86.5-93.5 %) in every seed; at 0.1 "
        "it is level with Alg2 (Com - Alg2 -1.8 [-7.3, 3.7] points) and Com1 (1.0 [-3.8, 5.7]), so 'the best "
        "at 0.1' fails as com-best does there: a difference inside the interval. Kept."),
    "stagnate": (
        f"Diagnosis on {RUN}: both still lose success from 0.15 to 0.2 (pooled: Alg1 -3.2 [-6.3, -0.2], "
        "Alg2 -5.5 [-8.8, -2.2] points); the criterion allows 5 points, which Alg2 exceeds in seed 0 (32 -> "
        "22 %) and not in seeds 1 and 2. The decline is the drift's (N(0, sigma) m per tick on every move, "
        "the study's get_odometry_from_commands, row 27), the same for every algorithm; the controller "
        "variant that flattens the curves (a controller period of 2 ticks, study_timing/README.md) is not "
        "the study's timing (row 26). Kept."),
    "com-40": (
        f"Diagnosis on {RUN}: Com at 0.2 is 30.7 [26.2, 35.2] % pooled (32, 32, 29 % per seed): the "
        "interval straddles the criterion's edge (30 %) and excludes the paper's 40 %. Com's drift loss is "
        "the smallest of the five (com-gradual) but it starts at 54.5 % (the study, on its maps: 61.5 %); "
        "no rule difference in Com's code was found (study_code_diff rows 1-17). Kept."),
    "fn-alg2-variance": (
        f"Diagnosis on {RUN}: p_FN 0 and 1 are deterministic (the 3 seeds are copies): Alg2's length "
        "std is 1.74 at p_FN 0 and 1.69 at 1, while the std of its successes rises 1.35 -> 1.38. The std of "
        "all runs is set by the time-outs (about 6x the optimum each), and p_FN 1, which switches off the "
        "recognition of stored hit points, makes Alg2 succeed more here (88 -> 91 % on arenas 0-99: it "
        "rescues arenas 27, 61, 68, 79, 80, 95 and loses 30, 41, 88). Arena 27 (episode seed 0, replayed on "
        "the CPU, same path as the sweep's): the runs at p_FN 0 and 1 are the same until tick 1866, 139 s "
        "after the third hit, where Alg2 meets a stored hit point and reverses (alg_2_controller.py at "
        "2d7ed26 lines 135-141: checkHitPoints within the 0.5 m box -> ROTATE_180; study_code_diff rows "
        "19-20), goes back the way it came with 113 s left and runs out of time; with p_FN 1 it follows on, "
        "leaves at tick 2194 and arrives at 232 s. The reversal is the study's rule; it costs here because "
        "the generated arenas' loops close late (study_code_diff, arena 14). Kept."),
    "all-worse": (
        f"Diagnosis on {RUN}: every algorithm loses success under drift and distance noise, but Alg2 gains "
        "under recognition failures: 88 -> 96 % at p_FP 0.025 (95-97 % in each seed) and 88 -> 91 % at "
        "p_FN 1. Both follow from its reversal at a stored hit point, which on these arenas costs more than "
        "it rescues (fn-alg2-variance): p_FN 1 switches it off, and a false positive drawn every "
        "wall-following tick (alg_2_controller.py at 2d7ed26 lines 135-136, rand_FP < p_fp) reverses Alg2 within "
        "seconds of each hit, once per hit (rotated_half_once), which rescues arenas 21, 27, 54, 68, 73, 78, "
        "79, 80, 95 and loses 11 (seed 0). Both are the study's rules. Kept."),
    "table-d2": (
        f"Diagnosis on {RUN}: 6 of 10 pairs agree in every seed; the four that do not are Com's. Com's mean "
        "length at sigma 0 under the study's metric (3.03) equals Bug2's and Alg1's (3.03, 3.07) and exceeds "
        "Com1's and Alg2's (2.59, 2.48), the reverse of the paper's grouping. A mean over all runs is set by "
        "the time-outs (45.5 % of Com's runs at sigma 0, median 5.4x the optimum), so the test reads Com's "
        "success (54.5 %; the study on its maps 61.5 %), not a rule of its path. Kept."),
    "table-d3": (
        f"Diagnosis on {RUN}: 6 of 10 pairs agree; Com1-Alg1, Com1-Alg2, Bug2-Alg2 and Alg1-Alg2 do not. "
        "The paper's D.3 has Com1, Bug2 and Alg1 alike and Alg2 apart (the study's result files: 88.5, 89, "
        "88 and 95 %); here Com1 is the highest (93.5 %), Alg2 2.5 points below it (91 %), Bug2 88 and Alg1 "
        "86.5 %. The pairs turn on differences of 1.5-7 points on 200 arenas, each algorithm within 10 "
        "points of 90 % (others-90, reproduced). Alg1 against Bug2 at sigma 0 (5 arenas where Alg1 alone "
        "fails, 2 the reverse; exact McNemar p 0.45): arenas 21, 86, 139, 146, 151 replayed, the first "
        "departure is the hit (Alg1 at d + 0.1, alg_1_controller.py line 119; Bug2 at d, bug_2_controller.py "
        "line 106: 4 ticks earlier), then in arena 86 the M-line crossing at tick 2436 (1.67 m from the "
        "target) that Alg1's 0.02 slope window misses between two ticks (line 135), in 21 an orbit round a "
        "small wall piece (wall_following.py ROTATE_AROUND_CORNER, line 115: back to following only aligned "
        "and within 1.5 rad), in 139 a route 0.1 m farther out that passes the target just outside 1 m, in "
        "146 a route with no M-line tick closer than the hit point in 300 s (Bug2's and 151's CPU replays "
        "part from the GPU runs late: float32 chaos). All are the study's rules. Kept."),
}
