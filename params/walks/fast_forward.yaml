# A fast forward walk (issue #13 item 7): 8 cm steps every 0.4 s, 20 cm/s (the seed's forward
# walk: 5 cm every 0.7 s, 7 cm/s). `wpg simulate --footsteps params/walks/fast_forward.yaml
# --closed-loop`. What the seed's parameters break at this pace, and the overrides that fix it:
t_ss: 0.35             # s. Most of the step in single support: the swing foot travels 16 cm in
t_ds: 0.05             # t_ss (cubic peak 1.5 x 16 / 0.35 = 0.69 m/s); at 0.3 + 0.1 the knees
                       # hit their 6.4 rad/s bound (the PIK then leaves the foot behind)
z_c: 0.25              # m. The knees bend more (0.26: the near-straight knee needs ~9 rad/s per
                       # m/s of hip height change); the lateral sway of a 0.4 s step is smaller,
                       # so the ankle roll keeps 5 deg of its limit (the seed's 0.7 s step at 0.25
                       # does not)
elevation_ratio: 0.08  # z_elev = 0.08 z_c = 2.0 cm (the seed's 0.15: 3.9 cm, lifted in 0.175 s:
                       # the swing knee saturates). NAO walkers lift 1.5-2 cm.
landmark: [1.0, 1.0, 0.5]
steps:   # [sx (m), sy (m), stheta (deg)], each in the frame of the previous footstep (Fig. 4.1)
  - [0.0, 0.1125, 0]   # the left foot out to the walking width
  - [0.04, -0.1125, 0] # half a step to speed up ...
  - [0.08, 0.1125, 0]
  - [0.08, -0.1125, 0]
  - [0.08, 0.1125, 0]
  - [0.08, -0.1125, 0]
  - [0.08, 0.1125, 0]
  - [0.08, -0.1125, 0]
  - [0.08, 0.1125, 0]
  - [0.08, -0.1125, 0]
  - [0.08, 0.1125, 0]
  - [0.08, -0.1125, 0]
  - [0.04, 0.1125, 0]  # ... half a step to slow down
  - [0.0, -0.1125, 0]  # feet side by side
