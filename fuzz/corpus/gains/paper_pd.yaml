# PD+PD (Lee, Leok, McClamroch 2010) gains, normalised by mass and inertia.
# Outer: the third, best set of Table 6 of Xia et al. 2017 (kp = 18, kd = 10).
# Inner: not given in the paper; kR = 50, kw = 15 put the linearised attitude poles
# at -5 and -10 rad/s, where the SMC inner loop of Table 2 Case 2 puts them.
schema: quadsmc.gains/1
controller: pd
outer:
  kp: [18, 18, 18]           # [1/s^2]
  kd: [10, 10, 10]           # [1/s]
inner:
  kR: [50, 50, 50]           # [1/s^2]
  kw: [15, 15, 15]           # [1/s]
