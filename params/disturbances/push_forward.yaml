# A 1.5 N·s push forward on the torso in the middle of the forward walk (t = 4.85 s of 9.7).
pushes:
  - {impulse: 1.5, direction_deg: 0, at: 4.85, duration: 0.1}
