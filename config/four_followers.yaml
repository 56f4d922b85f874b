# Beyond the paper: four followers in two ranks behind the reference, started out of place.
# The lower-priority robot of a colliding pair yields to its two nearest higher-priority
# robots within range; P_x is designed automatically (target_design: auto).
/**:
  ros__parameters:
    scenario: four_followers
    robots: [reference, follower1, follower2, follower3, follower4]
    reference:
      priority: 0
      pose: [0.0, 0.0, 1.5707963267948966]
      path: straight
      u_r: [5.0, 0.0]
    follower1:
      priority: 1
      pose: [6.0, -6.0, 1.5707963267948966]
      clearance: [6.0, 6.0]
    follower2:
      priority: 2
      pose: [10.0, 2.0, 2.356194490192345]
      clearance: [-6.0, 6.0]
    follower3:
      priority: 3
      pose: [-8.0, -4.0, 0.7853981633974483]
      clearance: [6.0, 14.0]
    follower4:
      priority: 4
      pose: [-2.0, -12.0, 1.5707963267948966]
      clearance: [-6.0, 14.0]
    D: 2.25
    d: 1.0
    R_bar: 25.0
    T_r: 1.5
    gain: [2.83, 2.83]
    p: 2
    q: 3
    target_design: auto
    dt: 0.0001
    duration: 12.0
