# The paper's second scenario (sec. IV, Table 2, Figs. 9-10): follower 2's formation target is
# inside the accessible area. Note: the followers start 6.0 apart, inside the 2 (D + d) = 6.5
# clearance of eq. (5), so the check of Fig. 1 fires at t = 0 (see docs/reproduction.md).
# lambda as in paper_outside.yaml (the paper does not give it).
/**:
  ros__parameters:
    scenario: paper_inside
    robots: [reference, follower1, follower2]
    reference:
      priority: 0
      pose: [0.0, 0.0, 1.5707963267948966]     # [0, 0, pi/2]
      path: straight
      u_r: [5.0, 0.0]
    follower1:
      priority: 1
      pose: [8.0, -3.0, 3.9269908169872414]    # [8, -3, 5 pi/4]
      clearance: [6.0, 6.0]
    follower2:
      priority: 2
      pose: [8.0, -9.0, 1.9634954084936207]    # [8, -9, 5 pi/8]
      clearance: [-6.0, 6.0]
    D: 2.25
    d: 1.0
    R_bar: 25.0
    T_r: 1.5
    gain: [2.83, 2.83]
    p: 2
    q: 3
    strategy: paper             # the paper's method as printed (lookahead: docs/safety.md)
    target_design: fixed
    l_desired: [17.0515, 13.8432]
    dt: 0.0001
    duration: 12.0
