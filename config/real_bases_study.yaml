# The study of docs/real_bases.md: formation study real_bases_study
# Bases that cannot change speed at once, and a camera with its own rate. The same starts for
# every strategy (a batch's starts are the seed's first ones). Seed 2033: not a development
# seed (development used 101-119) and not spent (2029-2032 were: runs of each were looked
# at, sessions 12, 16, 17 and 19-20; 2027 and 2028 are the safety and comparison studies').
study:
  seed: 2033
  dt: 0.001
  duration: 20.0
  strategies: [lookahead, paper, cbf]
  conditions:
    a:                                  # acceleration limits
      accel_max: 20.0
      alpha_max: 40.0
    b:                                  # a differential drive with a motor lag, and (a)
      robot_model: diff_drive
      wheel_base: 4.0
      wheel_speed_max: 20.0
      motor_time_constant: 0.1
      accel_max: 20.0
      alpha_max: 40.0
    c:                                  # a camera at 30 Hz, 50 ms late, 2% lost; noise; delay
      pose_rate: 30.0
      pose_latency: 0.05
      pose_dropout: 0.02
      odom_noise: [0.02, 0.008726646259971648]
      command_delay: 0.02
    d:                                  # (b) and (c) together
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
  scenarios:                            # starts per batch: the paper's and the CBF's
    paper_outside: 1000
    paper_inside: 1000
    six_followers: 1000
    twelve_followers: 300
  samples:                              # the designed strategy's
    lookahead:
      paper_outside: 2000
      paper_inside: 2000
      six_followers: 500
      twelve_followers: 500
    lookahead/d:
      paper_outside: 10000
      paper_inside: 10000
      six_followers: 2000
      twelve_followers: 1000
