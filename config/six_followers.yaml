# Beyond the paper: 6 followers in ranks behind the reference, started scattered
# (formation_ros.scenarios.formation_scenario(6, seed=1); uniform +-3 m, +-0.6 rad).
# A yielding robot takes as l-l leaders its two nearest higher-priority robots within
# range (README, "Leaders"); P_x is designed automatically. dt = 1e-3 s.
/**:
  ros__parameters:
    scenario: six_followers
    robots: [reference, follower1, follower2, follower3, follower4, follower5, follower6]
    reference:
      priority: 0
      pose: [0.0, 0.0, 1.5707963267948966]
      path: straight
      u_r: [5.0, 0.0]
    D: 2.25
    d: 1.0
    R_bar: 40.0
    T_r: 1.5
    gain: [2.83, 2.83]
    p: 2
    q: 3
    target_design: auto
    dt: 0.001
    duration: 12.0
    follower1:
      priority: 1
      clearance: [4.0, 6.0]
      pose: [5.583, -7.47, 1.5653]
    follower2:
      priority: 2
      clearance: [-4.0, 6.0]
      pose: [-2.268, -8.437, 1.0048]
    follower3:
      priority: 3
      clearance: [4.0, 14.0]
      pose: [6.015, -14.403, 1.8855]
    follower4:
      priority: 4
      clearance: [-4.0, 14.0]
      pose: [-6.987, -14.328, 1.8366]
    follower5:
      priority: 5
      clearance: [4.0, 22.0]
      pose: [2.373, -19.328, 2.0525]
    follower6:
      priority: 6
      clearance: [-4.0, 22.0]
      pose: [-6.816, -24.847, 1.6205]
