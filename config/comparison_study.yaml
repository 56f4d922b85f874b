# The comparison of docs/comparison.md: formation study comparison_study
# The same starts for every strategy: the paper's switching, the designed one (lookahead) and
# VR tracking through barrier certificates (cbf). Seed 2028: not a development seed.
# Since session 17 in the shape the issue "as fast as the fastest" asks (twenty-four
# followers, 1,000 starts; the exact model and the real-bases condition (d)); its last run,
# whole: docs/comparison/study_2028_session25.md (session 25, docs/comparison.md; its exact
# and (d) batches at their own core, as that page says).
study:
  seed: 2028
  dt: 0.001
  duration: 20.0
  strategies: [paper, lookahead, cbf]
  conditions:
    exact: {}
    d:                                  # real_bases_study.yaml's (d)
      robot_model: diff_drive
      wheel_base: 4.0
      wheel_speed_max: 20.0
      motor_time_constant: 0.1
      accel_max: 20.0
      alpha_max: 40.0
      pose_rate: 30.0
      pose_latency: 0.05
      pose_dropout: 0.02
      odom_noise: [0.02, 0.008726646259971648]
      command_delay: 0.02
  scenarios:
    paper_outside: 2000
    paper_inside: 2000
    six_followers: 2000
    twelve_followers: 2000
    twenty_four_followers: 1000
  # under (d) the first 500 starts of each scenario (250 of twenty-four followers): a start
  # under (d) costs 2-6 times one of the exact model; the whole study is then ~1.7 h of
  # the two cores (~3 h with every start under (d) too)
  samples:
    paper/d: &d_starts
      paper_outside: 500
      paper_inside: 500
      six_followers: 500
      twelve_followers: 500
      twenty_four_followers: 250
    lookahead/d: *d_starts
    cbf/d: *d_starts
