# The Monte-Carlo of docs/safety.md: formation study safety_study
# Every strategy meets the same starts (a draw does not depend on the strategy). The seed is
# not one the lookahead strategy was developed on (seeds 5 and 6, docs/safety.md).
study:
  seed: 2027
  dt: 0.001
  duration: 20.0
  strategies: [paper, lookahead]
  conditions:
    exact: {}
    disturbed:                          # odometry noise 2 cm, 0.5 deg; commands 20 ms late
      odom_noise: [0.02, 0.008726646259971648]
      command_delay: 0.02
  scenarios:                            # starts per batch
    paper_outside: 10000
    paper_inside: 10000
    six_followers: 2000
    twelve_followers: 2000
