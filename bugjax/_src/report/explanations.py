"""Why a finding of the paper is not reproduced: the diagnosis, finding by finding.

Each entry names the run it was made on, the numbers with their 95 % intervals (a cluster
bootstrap over arenas, ``precision.cluster_bootstrap``), the episodes replayed (arena seed, episode
seed, noise), the rule of the study's code that decides them (``knmcguire/bug_algorithms``, file and
line at the commit that made the paper's results: ``bc4fee7`` for Fig. 11, ``2d7ed26`` for the
recognition studies) and why the difference is kept. ``findings.evaluate`` attaches an entry to its
finding's verdict when that verdict is "not reproduced" or "seed-dependent"; the report prints it
under the findings table, and a failing finding without an entry is listed as undiagnosed. The
per-finding rows with the same evidence are ``experiments/results/study_code_diff.md``, "The
findings"; the measurements are ``experiments/results/study_h100_corner/README.md``.
"""

from __future__ import annotations

SCALE = ("the scale sweep (engine_h100/scale_600k: 2,000 arenas x 10 episode seeds, H100, code 0abc1fdad6eeabc3; "
         "differences in points, 95 % percentile bootstrap over arenas of the per-arena mean over seeds, 2,000 resamples)")
RUN = "study_h100_corner (H100, code 8656dedc2b7c61b9, 3 episode seeds per arena, corner_extra 0.3, corner_wrap 0)"

EXPLANATIONS: dict[str, str] = {
    "deepest-dive": (
        f"Diagnosis on {RUN}: the two deepest dives 0 -> 0.05 are Alg1's and Bug2's, the M-line Bugs "
        "(pooled drops, points: Alg1 37.2 [32.0, 42.3], Bug2 31.5 [26.8, 36.5], Com1 25.7 [21.5, 29.8], "
        "Alg2 25.2 [20.8, 29.5]; Alg2's drop is 6.3 [0.2, 12.5] below Bug2's), in every seed (seed 0: Bug2 and "
        "Alg1 level at 33.5). Bug2 and Alg1 "
        "leave a wall only on the M-line slope test of the odometry estimate (bug_2_controller.py line 115, "
        "window 0.1; alg_1_controller.py line 135, window 0.02; at bc4fee7 every position, range and bearing "
        "is the estimate's, as in bugjax: study_code_diff rows 18, 27), and a drift of N(0, 0.05) m per tick "
        "is 1 m after 400 ticks, far wider than either window. Alg2 and Com1 leave on the estimated range and "
        "a free front (alg_2_controller.py line 133, i_bug_controller.py line 113), which the drift bends "
        "less; Alg2's one extra rule, the reversal at a stored hit point, matches within a 0.5 m box. Arena 122 "
        "(episode seed 0; Bug2 replayed on the CPU at sigma 0 and 0.05, paths as the sweep's; Alg2 and Com1 "
        "succeed at every level in 483-491 ticks): both Bug2 runs hit at tick 242 at the same true point, "
        "the drifted estimate already 1.06 m off; at tick 264 that estimate is 0.08 m from the M-line while the "
        "true pose is 0.36 m from it, so the drifted run leaves the wall there (the noise-free run follows on "
        "and leaves at tick 579), hits again at 274, leaves again at 463 on the estimate, hits "
        "a third time at 595 and times out (87.98 m). The rule acts as the study's would on the same estimate. "
        "No rule of the study's code makes Alg2 lean on the estimate more than Com1; the paper's ranking is "
        "read off its Fig. 11(a) curves (the text gives no numbers). "
        f"On {SCALE} the order holds firmly: drops 0 -> 0.05 Alg1 36.9 [35.4, 38.2], Bug2 30.2 [28.9, 31.5], Com1 25.1 [24.1, 26.2], Alg2 23.7 [22.6, 24.7], Com 4.4 [3.7, 5.2]; Alg2's is 6.6 [5.0, 8.0] below Bug2's. Kept."),
    "com-best": (
        f"Diagnosis on {RUN}: Com is separably the best only at 0.2 (Com - Alg2 5.3 [0.8, 9.7], Com - Com1 "
        "7.3 [3.2, 11.3] points). At 0.1 (Com - Alg2 -2.0 [-7.7, 3.7], Com - Com1 1.5 [-3.7, 6.7]) and 0.15 "
        "(3.2 [-2.0, 8.3], 3.8 [-1.3, 9.0]) the three Angle-Bugs cannot be told apart at 200 arenas x 3 "
        "seeds, and Alg2 is 0.5-3 points above Com at 0.1 in every seed; Com is above both M-line Bugs "
        "at 0.1-0.2 (by 9.2-15.7 points, intervals clear of 0). The criterion (Com highest at every level) "
        "fails on a difference the data cannot resolve, not on a rule: Com's drift loss is the smallest "
        "(com-gradual, reproduced) and its start is 54.5 % (com-60, reproduced). "
        f"On {SCALE}: Com is separably the best at 0.15 (Com - Alg2 3.9 [2.8, 5.0], Com - Com1 5.0 [3.9, 6.0]) and 0.2 (5.5 [4.5, 6.5], 6.5 [5.5, 7.5]), and level with both at 0.1 (-0.8 [-2.1, 0.5], 0.7 [-0.5, 1.9]): the finding holds above 0.1, and at 0.1 the three Angle-Bugs are within 2 points of each other. Kept."),
    "worst-to-best": (
        f"Diagnosis on {RUN}: Com is the worst at sigma 0 (54.5 % against 86.0-93.5 %) in every seed; at 0.1 "
        "it is level with Alg2 (Com - Alg2 -2.0 [-7.7, 3.7] points) and Com1 (1.5 [-3.7, 6.7]), so 'the best "
        "at 0.1' fails as com-best does there: a difference inside the interval. "
        f"On {SCALE} Com is the worst at 0 (61 % against 86-94 %) and level with Alg2 and Com1 at 0.1 (-0.8 [-2.1, 0.5], 0.7 [-0.5, 1.9]); it is the best, separably, from 0.15. Kept."),
    "stagnate": (
        f"Diagnosis on {RUN}: from 0.15 to 0.2 Alg2 still loses success (pooled -5.0 [-8.2, -1.8] points) "
        "and Alg1 is flat within its interval (-2.5 [-5.7, 0.7]); the criterion allows 5 points, which Alg2 "
        "exceeds in seed 0 (32.5 -> 24.5 %) and not in seeds 1 and 2 (28.5 -> 26.5, 30.0 -> 25.0 %). The "
        "decline is the drift's (N(0, sigma) m per tick on every move, "
        "the study's get_odometry_from_commands, row 27), the same for every algorithm; the controller "
        "variant that flattens the curves (a controller period of 2 ticks, study_timing/README.md) is not "
        "the study's timing (row 26). "
        f"On {SCALE} both still decline from 0.15 to 0.2: Alg1 -4.2 [-4.7, -3.6], Alg2 -6.7 [-7.3, -6.1] points; the stagnation is not there at 2,000 arenas either. Kept."),
    "com-40": (
        f"Diagnosis on {RUN}: Com at 0.2 is 30.7 [26.2, 35.3] % pooled (31.5, 31.5, 29.0 % per seed): the "
        "interval straddles the criterion's edge (30 %) and excludes the paper's 40 %. Com's drift loss is "
        "the smallest of the five (com-gradual) but it starts at 54.5 % (the study, on its maps: 61.5 %); "
        "no rule difference in Com's code was found (study_code_diff rows 1-17). Kept."),
    "all-worse": (
        f"Diagnosis on {RUN}: every algorithm loses success under drift and distance noise, but Alg2 gains "
        "under recognition failures: 89 -> 95 % at p_FP 0.025 (95-97 % in each seed) and 89 -> 90 % at "
        "p_FN 1. Both follow from its reversal at a stored hit point (alg_2_controller.py at 2d7ed26 lines "
        "135-141: checkHitPoints within the 0.5 m box -> ROTATE_180; study_code_diff rows 19-20), which on "
        "these arenas costs about as much as it rescues: p_FN 1 switches it off, rescuing arenas 27, 61, 68, "
        "79 and losing 30, 41, 88 (the same in every seed), and a false positive drawn every "
        "wall-following tick (lines 135-136, rand_FP < p_fp) reverses Alg2 within "
        "seconds of each hit, once per hit (rotated_half_once), which rescues arenas 21, 27, 54, 68, 73, 79, "
        "80 and loses 11 (seed 0). Both are the study's rules. Kept."),
    "table-d2": (
        f"Diagnosis on {RUN}: 6 of 10 pairs agree in every seed; the four that do not are Com's. Com's mean "
        "length at sigma 0 under the study's metric (3.03) is level with Bug2's and Alg1's (3.09, 3.09) and "
        "exceeds Com1's and Alg2's (2.58, 2.47), the reverse of the paper's grouping. A mean over all runs is "
        "set by the time-outs (45.5 % of Com's runs at sigma 0, median 5.4x the optimum), so the test reads "
        "Com's success (54.5 %; the study on its maps 61.5 %), not a rule of its path. Kept."),
    "table-d3": (
        f"Diagnosis on {RUN}: 6 of 10 pairs agree; Com1-Bug2, Com1-Alg1, Com1-Alg2 and Alg1-Alg2 do not. "
        "The paper's D.3 has Com1, Bug2 and Alg1 alike and Alg2 apart (the study's result files: 88.5, 89, "
        "88 and 95 %); here Com1 is the highest (93.5 %), Alg2 1 point below it (92.5 %), Bug2 86.0 and Alg1 "
        "86.5 %: Com1 is told apart from the M-line Bugs (p 0.016, 0.027) and not from Alg2 (p 0.767), and "
        "Alg1-Alg2 is kept alike (p 0.063) where Bug2-Alg2 is not (p 0.047). The pairs turn on "
        "differences of 0.5-7.5 points on 200 arenas, each algorithm within 10 points of 90 % (others-90, "
        "reproduced). Alg1 against Bug2 at sigma 0: 4 arenas where Alg1 alone fails (10, 37, 120, 143), 5 the "
        "reverse (1, 95, 151, 178, 196; exact McNemar p 1.0), every one of the nine a time-out (3000 ticks, "
        "no collision). Arena 37 replayed (episode seed 0, CPU, as the sweep's): Alg1 hits at tick 164, 7 ticks before Bug2 (171), "
        "leaves on the M-line at 320 (Bug2 at 286, which then arrives at 47.1 s), hits again at 428 and "
        "from there orbits a small wall piece 1.3-3.4 m from the target for the remaining 257 s, a corner arc, a "
        "wall ahead, a short align and the next arc, never back to following (wall_following.py "
        "ROTATE_AROUND_CORNER, line 115: back to following only aligned and within 1.5 rad). 10, 120 and 143 "
        "replayed the same way (Alg1 hits at tick 104, Bug2 at 108 in each): in 10 and 143 Alg1 steps over "
        "its 0.02 slope window on the crossing where Bug2 leaves (slope difference +0.035 to -0.032 at ticks "
        "2539-2540, 1.05 m from the target; +0.0203 to -0.0205 at 593-594, 1.5 m from it), then follows away "
        "from the target for the last 46 s (10) or round the whole obstacle for 240 s (143); in 120 a corner "
        "arc 0.04 m wider (side reading + 0.3, wall_following.py line 155) misses the aligned window at tick "
        "1826 and a later corner takes it on a detour, 154 ticks behind Bug2 on the same route and 1.91 m "
        "from the target at 300 s. The 40-arena CPU run of corner_extra 0.3 (study_code_diff row 29) has "
        "the same Alg1-only failures 10 and 37 and Bug2-only 1. "
        "The two differ by the study's rules: Alg1 hits at d + 0.1 (alg_1_controller.py line 119; Bug2 at d, "
        "bug_2_controller.py line 106) and leaves on a 0.02 slope window (line 135; Bug2 0.1, line 115). Kept."),
}
