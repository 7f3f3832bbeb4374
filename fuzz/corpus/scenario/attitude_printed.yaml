# Section 4.1 with eq. (35) exactly as printed. That matrix has det = -1: it is a
# reflection, not a rotation (docs/errata.md E3), so it runs only behind the explicit flag.
# The paper's Table 3 matches this run better than the proper one.
name: attitude_printed
vehicle: paper_table1
controller: smc
gains: paper_smc
duration_s: 10
trajectory: {type: attitude, printed_improper: true}
allow_improper_reference: true
