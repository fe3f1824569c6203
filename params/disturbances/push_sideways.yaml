# A 1.2 N·s push to the left (+y) on the torso mid-walk.
pushes:
  - {impulse: 1.2, direction_deg: 90, at: 4.85, duration: 0.1}
