# Section 4.1: inner loop alone tracking R_d = Rz(pi t) Rx(-pi/2), the proper rotation
# closest to the printed eq. (35) (docs/errata.md E3), from R = I at rest: a 90 degree initial
# error. Gains: Table 2 Case 2. No position is tracked (thrust is zero).
name: attitude
vehicle: paper_table1
controller: smc
gains: paper_smc
duration_s: 10
trajectory: {type: attitude, printed_improper: false}
