# The paper's first scenario (sec. IV, Table 1, Figs. 7-8): follower 2's formation target is
# outside the accessible area at the first collision.
# The paper does not give the VR gain lambda. With the collision check at every step of
# dt = 1e-4 s, lambda = 2.83 I puts the first collision of Table 1 at t = 0.3925; it is this
# project's default for both paper scenarios (see docs/reproduction.md).
/**:
  ros__parameters:
    scenario: paper_outside
    robots: [reference, follower1, follower2]
    reference:
      priority: 0
      pose: [0.0, 0.0, 1.5707963267948966]     # [0, 0, pi/2]
      path: straight
      u_r: [5.0, 0.0]
    follower1:
      priority: 1
      pose: [6.0, -6.0, 1.5707963267948966]    # [6, -6, pi/2]
      clearance: [6.0, 6.0]                    # (r, l)
    follower2:
      priority: 2
      pose: [10.0, 2.0, 2.356194490192345]     # [10, 2, 3 pi/4]
      clearance: [-6.0, 6.0]
    D: 2.25
    d: 1.0
    R_bar: 25.0
    T_r: 1.5
    gain: [2.83, 2.83]          # diag(lambda), not given by the paper (see above)
    p: 2
    q: 3
    strategy: paper             # the paper's method as printed (lookahead: docs/safety.md)
    target_design: fixed        # Table 1 uses constant (l_13^d, l_23^d)
    l_desired: [18.1325, 10.0]  # to leader 1 (the reference) and leader 2 (follower 1)
    dt: 0.0001
    duration: 12.0
