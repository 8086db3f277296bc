"""The HMFOA paper's published data (Shi et al., Math. Probl. Eng. 2020), copied in-tree.

Source: the paper's Tables 1-6 and eq. 25, as transcribed in the project's shared
``paper-tables.json``.  Units: Table 1 lengths in mm and angles in degrees; Table 5 joint
values in radians.  Table 6 entries are desired minus actual (T* - T).  Known copy errors
in Table 3 (kept as printed): IFOA f1 Std equals FOA f1 Std; IFOA f1 Worst equals FOA f1 Best.
"""

from __future__ import annotations

#: The six algorithms in the order of the paper's tables.
ALGORITHMS = ["FOA", "LGMS-FOA", "AE-LGMS-FOA", "IFOA", "SFOA", "HMFOA"]

#: Columns of Table 1.
YUMI_LEFT_DH_COLUMNS = ("d_mm", "theta_offset_deg", "a_mm", "alpha_deg", "lower_deg", "upper_deg")

#: Table 1: standard DH (eq. 1) of the YuMi left arm; theta is a constant joint offset.
YUMI_LEFT_DH = [
    (166, 0, -30, -90, -168.5, 168.5),
    (0, 0, 30, 90, -143.5, 43.5),
    (251.5, 0, 40.5, -90, -123.5, 80),
    (0, -90, 40.5, -90, -290, 290),
    (265, 180, 27, -90, -88, 138),
    (0, 0, -27, 90, -229, 229),
    (36, 0, 0, 0, -168.5, 168.5),
]

#: Eq. 25: the desired end-effector pose (mm).
IK_TARGET = [
    [-0.4294219697, -0.3634256892, 0.8267518009, 16.0540518588],
    [0.8450970831, 0.1610933636, 0.5097645028, 66.8595013541],
    [-0.3184457443, 0.9175896123, 0.2379529604, 243.1491200419],
    [0, 0, 0, 1],
]

#: Eq. 24: the weight of the position error (per mm).
IK_LAMBDA = 0.01

#: Table 4: a run succeeds when its best fitness is below this.
IK_SUCCESS_THRESHOLD = 1e-09

#: Section 4.1: experiment settings and the algorithms' parameters.
SETTINGS = {
    "benchmarks": {"dim": 30, "pop_size": 60, "max_iter": 1000, "runs": 50},
    "ik": {"dim": 7, "pop_size": 100, "max_iter": 1000, "runs": 50},
    "LGMS-FOA": {"omega0": 1, "alpha": 0.95, "n": 0.005},
    "AE-LGMS-FOA": {"p": 0.005, "omega0": 1, "n": 10, "elite_fraction": 0.8},
    "FOA": {"init_zone": [0, 10], "step": [-1, 1]},
    "IFOA": {"local_fraction": 0.5, "omega": 0.3},
}

#: Table 2: the search space [lo, hi]^D of f1..f8.
TABLE2_SEARCH_SPACE = {
    "f1": (-100, 100),
    "f2": (-30, 30),
    "f3": (-100, 100),
    "f4": (-10, 10),
    "f5": (-600, 600),
    "f6": (-5.12, 5.12),
    "f7": (-100, 100),
    "f8": (-100, 100),
}

#: Table 3: Best/Mean/Worst/Std of 50 runs, D = 30, m = 60, T = 1000.
TABLE3 = {
    "f1": {
        "FOA": {
            "Best": 0.000141177,
            "Mean": 0.0004623815,
            "Worst": 0.0004794164,
            "Std": 1.432076e-06,
        },
        "LGMS-FOA": {
            "Best": 3.466251e-40,
            "Mean": 5.019091e-40,
            "Worst": 7.370712e-40,
            "Std": 9.099148e-41,
        },
        "AE-LGMS-FOA": {
            "Best": 1.911653e-19,
            "Mean": 3.351138e-18,
            "Worst": 1.821983e-17,
            "Std": 3.523805e-18,
        },
        "IFOA": {
            "Best": 0.0001356467,
            "Mean": 0.0001387048,
            "Worst": 0.000141177,
            "Std": 1.432076e-06,
        },
        "SFOA": {
            "Best": 3.625604e-05,
            "Mean": 3.721975e-05,
            "Worst": 3.830758e-05,
            "Std": 4.633699e-07,
        },
        "HMFOA": {"Best": 0.0, "Mean": 0.0, "Worst": 0.0, "Std": 0.0},
    },
    "f2": {
        "FOA": {"Best": 27.244893, "Mean": 28.693051, "Worst": 32.020138, "Std": 0.892672},
        "LGMS-FOA": {"Best": 26.430489, "Mean": 28.056813, "Worst": 29.377247, "Std": 0.640186},
        "AE-LGMS-FOA": {"Best": 26.945519, "Mean": 27.956949, "Worst": 28.994375, "Std": 0.497804},
        "IFOA": {"Best": 27.752978, "Mean": 28.228172, "Worst": 28.596902, "Std": 0.23289},
        "SFOA": {"Best": 28.688393, "Mean": 28.722672, "Worst": 28.774159, "Std": 0.02431},
        "HMFOA": {"Best": 0.0, "Mean": 0.0, "Worst": 0.0, "Std": 0.0},
    },
    "f3": {
        "FOA": {"Best": 0.133342, "Mean": 0.138847, "Worst": 0.143332, "Std": 0.001782},
        "LGMS-FOA": {"Best": 0.029958, "Mean": 0.923459, "Worst": 4.750825, "Std": 1.030883},
        "AE-LGMS-FOA": {"Best": 0.0003335927, "Mean": 0.006701, "Worst": 0.036739, "Std": 0.007965},
        "IFOA": {"Best": 0.039419, "Mean": 0.040155, "Worst": 0.040996, "Std": 0.0003230054},
        "SFOA": {
            "Best": 1.503231e-05,
            "Mean": 2.124765e-05,
            "Worst": 3.58319e-05,
            "Std": 4.625523e-06,
        },
        "HMFOA": {"Best": 0.0, "Mean": 0.0, "Worst": 0.0, "Std": 0.0},
    },
    "f4": {
        "FOA": {"Best": 0.118299, "Mean": 0.119498, "Worst": 0.121374, "Std": 0.0006145446},
        "LGMS-FOA": {"Best": 2.814927e-13, "Mean": 0.010992, "Worst": 0.103356, "Std": 0.021724},
        "AE-LGMS-FOA": {
            "Best": 7.590946e-09,
            "Mean": 4.956341e-06,
            "Worst": 0.0002242247,
            "Std": 3.133953e-05,
        },
        "IFOA": {"Best": 0.0634, "Mean": 0.064237, "Worst": 0.06488, "Std": 0.0002749579},
        "SFOA": {"Best": 0.0358, "Mean": 0.035856, "Worst": 0.035957, "Std": 3.254229e-05},
        "HMFOA": {"Best": 0.0, "Mean": 0.0, "Worst": 0.0, "Std": 0.0},
    },
    "f5": {
        "FOA": {
            "Best": 2.409987e-05,
            "Mean": 2.481638e-05,
            "Worst": 2.562478e-05,
            "Std": 3.167733e-07,
        },
        "LGMS-FOA": {"Best": 0.0, "Mean": 0.005076, "Worst": 0.019697, "Std": 0.005384},
        "AE-LGMS-FOA": {"Best": 1.920686e-14, "Mean": 0.003841, "Worst": 0.024573, "Std": 0.006266},
        "IFOA": {
            "Best": 6.970412e-06,
            "Mean": 7.12102e-06,
            "Worst": 7.284919e-06,
            "Std": 7.113268e-08,
        },
        "SFOA": {
            "Best": 1.028335e-06,
            "Mean": 1.226157e-06,
            "Worst": 1.517875e-06,
            "Std": 9.53126e-08,
        },
        "HMFOA": {"Best": 0.0, "Mean": 0.0, "Worst": 0.0, "Std": 0.0},
    },
    "f6": {
        "FOA": {"Best": 0.092326, "Mean": 11.785692, "Worst": 79.015636, "Std": 16.989014},
        "LGMS-FOA": {"Best": 0.0, "Mean": 5.968559e-15, "Worst": 1.598721e-14, "Std": 3.440084e-15},
        "AE-LGMS-FOA": {
            "Best": 0.0,
            "Mean": 6.430412e-15,
            "Worst": 1.598721e-14,
            "Std": 4.603335e-15,
        },
        "IFOA": {"Best": 0.026792, "Mean": 0.027441, "Worst": 0.028106, "Std": 0.0002965811},
        "SFOA": {"Best": 0.008531, "Mean": 0.008581, "Worst": 0.008613, "Std": 1.659589e-05},
        "HMFOA": {"Best": 0.0, "Mean": 0.0, "Worst": 0.0, "Std": 0.0},
    },
    "f7": {
        "FOA": {"Best": 0.016704, "Mean": 0.016867, "Worst": 0.01708, "Std": 9.602465e-05},
        "LGMS-FOA": {
            "Best": 1.509903e-14,
            "Mean": 2.376765e-14,
            "Worst": 3.996803e-14,
            "Std": 6.518431e-15,
        },
        "AE-LGMS-FOA": {
            "Best": 1.443619e-10,
            "Mean": 4.627204e-10,
            "Worst": 1.311684e-09,
            "Std": 2.675685e-10,
        },
        "IFOA": {"Best": 0.008752, "Mean": 0.008835, "Worst": 0.008934, "Std": 4.148766e-05},
        "SFOA": {"Best": 0.00474, "Mean": 0.004774, "Worst": 0.004807, "Std": 1.263296e-05},
        "HMFOA": {"Best": 8.881784e-16, "Mean": 8.881784e-16, "Worst": 8.881784e-16, "Std": 0.0},
    },
    "f8": {
        "FOA": {"Best": 0.0009296021, "Mean": 0.067527, "Worst": 1.109406, "Std": 0.163524},
        "LGMS-FOA": {"Best": 0.0, "Mean": 1.554312e-17, "Worst": 2.220446e-16, "Std": 5.329071e-17},
        "AE-LGMS-FOA": {
            "Best": 0.0,
            "Mean": 1.831868e-16,
            "Worst": 8.881784e-16,
            "Std": 2.332129e-16,
        },
        "IFOA": {
            "Best": 0.0002719695,
            "Mean": 0.0002772358,
            "Worst": 0.0002829657,
            "Std": 2.697164e-06,
        },
        "SFOA": {
            "Best": 7.178698e-05,
            "Mean": 7.458798e-05,
            "Worst": 7.696815e-05,
            "Std": 9.418096e-07,
        },
        "HMFOA": {"Best": 0.0, "Mean": 0.0, "Worst": 0.0, "Std": 0.0},
    },
}

#: Table 4: IK fitness over 50 runs (m = 100, T = 1000), SR in percent.
TABLE4 = {
    "FOA": {
        "Best": 2.3664845407,
        "Worst": 5.8858025146,
        "Mean": 5.7220157213,
        "Std": 0.48093695407,
        "SR_percent": 0,
    },
    "LGMS-FOA": {
        "Best": 0.0086689214717,
        "Worst": 1.5095793139,
        "Mean": 0.45801009616,
        "Std": 0.42380970796,
        "SR_percent": 0,
    },
    "AE-LGMS-FOA": {
        "Best": 0.00080997417917,
        "Worst": 1.3589677774,
        "Mean": 0.31026807967,
        "Std": 0.30905484214,
        "SR_percent": 0,
    },
    "IFOA": {
        "Best": 5.8509445796,
        "Worst": 6.1056362998,
        "Mean": 5.9634463791,
        "Std": 0.053295364512,
        "SR_percent": 0,
    },
    "SFOA": {
        "Best": 5.1327857288,
        "Worst": 8.3300837795,
        "Mean": 7.0334301557,
        "Std": 0.66812284973,
        "SR_percent": 0,
    },
    "HMFOA": {
        "Best": 4.8294701571e-16,
        "Worst": 0.091473267081,
        "Mean": 0.0021510704486,
        "Std": 0.012857130856,
        "SR_percent": 94,
    },
}

#: Table 5: one best joint solution per algorithm (radians).
TABLE5 = {
    "FOA": [
        0.0976126056,
        -1.0722179601,
        0.1066073486,
        5.0187740095,
        0.0666429414,
        0.0906599,
        0.9180238304,
    ],
    "LGMS-FOA": [
        -1.083913351,
        -2.4772682366,
        -0.4238387176,
        -4.5222500892,
        1.3790609675,
        1.3828761741,
        0.3766713486,
    ],
    "AE-LGMS-FOA": [
        -2.6595857928,
        -1.3854268665,
        -0.8803102621,
        -4.8530768097,
        0.0041955026,
        3.3703822119,
        -1.0054925913,
    ],
    "IFOA": [
        0.0879773602,
        0.1076406335,
        0.077847843,
        0.0983433196,
        0.3085488511,
        0.0943219901,
        0.0726914072,
    ],
    "SFOA": [
        0.2928215864,
        -0.32527842,
        0.2793738833,
        0.5282601969,
        0.3596046188,
        -0.2018160421,
        0.5789474603,
    ],
    "HMFOA": [
        -2.7714570693,
        -1.2864166263,
        -1.165930499,
        1.4498210529,
        0.3811435232,
        3.429941288,
        -0.3168192999,
    ],
}

#: Table 6: pose errors (desired - actual) of the Table 5 solutions.
TABLE6 = {
    "FOA": {
        "nx": -0.73284224305,
        "ny": -0.071127054555,
        "nz": -0.58011245465,
        "ox": 0.35307444229,
        "oy": -0.02393223149,
        "oz": 1.4888118509,
        "ax": 1.4548948573,
        "ay": 0.52392832745,
        "az": -0.5400159894,
        "px": 469.35429781,
        "py": 100.69936321,
        "pz": -297.40412354,
    },
    "LGMS-FOA": {
        "nx": 5.5511151231e-17,
        "ny": -1.1102230246e-16,
        "nz": -5.5511151231e-17,
        "ox": -5.5511151231e-17,
        "oy": -2.7755575616e-17,
        "oz": 0.0,
        "ax": 2.2204460493e-16,
        "ay": -1.1102230246e-16,
        "az": 0.0,
        "px": 5.3290705182e-14,
        "py": -0.86290277692,
        "pz": 0.0039893702441,
    },
    "AE-LGMS-FOA": {
        "nx": -5.5511151231e-17,
        "ny": 0.0,
        "nz": -1.1102230246e-16,
        "ox": -5.5511151231e-17,
        "oy": -8.3266726847e-17,
        "oz": 1.1102230246e-16,
        "ax": 1.1102230246e-16,
        "ay": -2.2204460493e-16,
        "az": -2.7755575616e-17,
        "px": -0.080995335681,
        "py": -2.082235369e-06,
        "pz": 0.0,
    },
    "IFOA": {
        "nx": -0.090361801676,
        "ny": 0.51834675479,
        "nz": 0.56375175368,
        "ox": -0.29259749224,
        "oy": -0.76512409616,
        "oz": 0.54731325106,
        "ax": -0.11134284726,
        "ay": 0.32173407939,
        "az": 0.52885327132,
        "px": -350.61043328,
        "py": 6.4331576044,
        "pz": -139.76150052,
    },
    "SFOA": {
        "nx": -0.069918463297,
        "ny": 0.19132713058,
        "nz": 0.34739363429,
        "ox": -0.065206087533,
        "oy": -0.43453605161,
        "oz": 0.17174065382,
        "ax": -0.057455356949,
        "ay": 0.04306283271,
        "az": 0.25711680884,
        "px": -192.42055348,
        "py": -85.433896652,
        "pz": -166.29175959,
    },
    "HMFOA": {
        "nx": 0.0,
        "ny": 0.0,
        "nz": 0.0,
        "ox": -5.5511151231e-17,
        "oy": -1.1102230246e-16,
        "oz": 0.0,
        "ax": 1.1102230246e-16,
        "ay": 0.0,
        "az": 2.7755575616e-17,
        "px": -3.5527136788e-15,
        "py": -1.4210854715e-14,
        "pz": 0.0,
    },
}

#: Table 6 entries: n, o, a are the columns of the rotation, p the position.
TABLE6_ENTRIES = ("nx", "ny", "nz", "ox", "oy", "oz", "ax", "ay", "az", "px", "py", "pz")
