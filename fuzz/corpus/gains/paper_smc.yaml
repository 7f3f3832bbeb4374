# SMC+SMC gains. Inner loop: Table 2, Case 2 of Xia et al. 2017 (the case the paper
# selects), epsilon = 0.5. The paper gives no outer-loop gains; these are the ones
# that bring the helix Case 1 run close to Table 4 (docs/errata.md,
# "Pitfalls"). Boundary layers replace sgn(s) with sat(s/phi).
schema: quadsmc.gains/1
controller: smc
outer:
  c: [1.35, 1.35, 1.35]      # [1/s]
  k: [1.29, 1.29, 1.29]      # [1/s]
  eta: [4.79, 4.79, 4.79]    # [m/s^2]
  phi: [0.1, 0.1, 0.1]       # [m/s]
inner:
  beta: [10, 10, 10]         # [1/s]
  lambda: [5, 5, 5]          # [1/s]
  gamma: [0.1, 0.1, 0.1]     # [rad/s^2]
  phi: [0.1, 0.1, 0.1]       # [rad/s]
  epsilon: 0.5
