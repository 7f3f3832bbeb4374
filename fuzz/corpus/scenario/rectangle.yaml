# Section 4.2.1, eq. (36) as corrected in docs/errata.md E4 (the printed one jumps):
# climb to 2 m, then a closed 2 m square at 0.5 m/s, psi_d = pi t (Figure 6).
name: rectangle
vehicle: paper_table1
controller: smc
gains: paper_smc
duration_s: 20
trajectory: {type: rectangle}
initial_state: {position_m: [0, 0, 0]}
