# Geometric PID (Lee's SE(3) controller with bounded integrals), normalised by mass and inertia.
# The paper has no PID; this is a reasoned default built on paper_pd:
#  - kp, kd, kR, kw are those of paper_pd (outer: Table 6's best PD set; inner poles at -5, -10 rad/s);
#  - ki = 10 puts the roots of s^3 + kd s^2 + kp s + ki at -7.9 and -1.06 +- 0.38j: the integral
#    settles in about 4 s without overshoot to speak of, and leaves the PD poles where they were;
#  - the integral may command at most 3 m/s^2 per axis (a 30 % mass error, or a steady force of 0.3 m g);
#  - the attitude integral is off (kI = 0): with the position integral on, a steady torque leaves only an
#    attitude offset of tau / (J kR), which the position loop does not see. Set kI > 0 to remove it.
schema: quadsmc.gains/1
controller: pid
outer:
  kp: [18, 18, 18]                  # [1/s^2]
  kd: [10, 10, 10]                  # [1/s]
  ki: [10, 10, 10]                  # [1/s^3]
  integral_limit_mps2: [3, 3, 3]    # |ki i_x| bound [m/s^2]
inner:
  kR: [50, 50, 50]                  # [1/s^2]
  kw: [15, 15, 15]                  # [1/s]
  kI: [0, 0, 0]                     # [1/s^3], 0: off
  integral_limit_radps2: [5, 5, 5]  # |kI i_R| bound [rad/s^2]
