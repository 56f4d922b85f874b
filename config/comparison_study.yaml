# The comparison of docs/comparison.md: formation study comparison_study
# The same starts for every strategy: the paper's switching, the designed one (lookahead) and
# VR tracking through barrier certificates (cbf). Seed 2028: not a development seed.
study:
  seed: 2028
  dt: 0.001
  duration: 20.0
  strategies: [paper, lookahead, cbf]
  conditions:
    exact: {}
  scenarios:
    paper_outside: 2000
    paper_inside: 2000
    six_followers: 2000
    twelve_followers: 2000
