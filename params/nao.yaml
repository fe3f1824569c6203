# NAO kinematic and dynamic model: the seed thesis, Appendix E, transcribed by hand.
#
# Conventions of the seed (sec. 2.5.2): every local frame is parallel to `world` in the zero
# configuration; `axis` is the joint axis a_j and `position` the vector b_j, both in the mother
# frame; `com`, `end_point` and `inertia` are in the body's own frame. SI units.
#
# Departures from the printed tables, each on purpose:
# - the leg roll limits are mirrored: the seed gives both hip rolls the right leg's range
#   [-45, 25] deg and both ankle rolls the left leg's [-25, 45]; the legs mirror each other
#   about x-z (as the seed's own arm rolls do, and NAO's joint pages: RHipRoll -45.29..21.74,
#   LHipRoll -21.74..45.29 deg), so LHipRoll is [-25, 45] and RAnkleRoll [-45, 25]. With the
#   torso held upright the swing leg needs the outward roll the printed left-hip row forbade
#   (test/core/test_model.py: every left/right pair mirrored).
# - limits: the seed prints two rows, "joint upper limit" and "joint lower limit", but the "upper"
#   row holds the smaller value and the "lower" row the larger (e.g. RKneePitch: upper 0, lower
#   130). They are labelled the wrong way round; we read each pair as the interval [min, max] and
#   store it as `limits_deg: [lower, upper]`.
# - inertia: the nine printed entries are kept as printed (rows xx xy xz / yx yy yz / zx zy zz).
#   The base (body 1) and RElbowRoll/LElbowRoll (bodies 19, 23) are slightly asymmetric
#   (e.g. base xy = -1.25e-5 vs yx = +1.247e-5, xz = -1.64e-4 vs zx = -1.95e-4): an inertia tensor
#   is symmetric, so wpg_core.model symmetrises every tensor as (I + I^T) / 2.
# - the seed gives identical limit intervals to both legs (e.g. hip roll [-45, 25] on the left as
#   on the right), where the real robot mirrors them; we keep the seed's numbers.
# - velocity limits are not in the seed: they come from NAO's URDF (naoV50_generated_urdf,
#   Aldebaran "Joints" pages): 4.16 rad/s for hip yaw-pitch, hip roll and ankle roll; 6.40 for
#   hip pitch, knee and ankle pitch; 8.27 for yaw / shoulder-pitch / elbow-yaw joints and 7.19 for
#   head pitch, shoulder roll and elbow roll.

gravity: 9.81                        # m/s^2, seed eq. 2.90 footnote

bodies:
  # id, mother: the seed's "Self ID" and "Mother ID". The base has no joint.
  - {id: 1, mother: 0, name: base, joint: null, mass: 1.02628,
     axis: [0, 0, 0], position: [0, 0, 0],
     com: [-0.0048, 6.00e-5, 0.0423], end_point: [0, 0, 0],
     inertia: [[0.0049674, -1.25e-5, -0.000164],
               [1.247e-5, 0.0047914, 2.478e-5],
               [-0.000195, 2.225e-5, 0.0015671]],
     limits_deg: [0, 0], velocity_limit: 0.0}

  # ---------------- right leg ----------------
  - {id: 2, mother: 1, name: RPelvis, joint: RHipYawPitch, mass: 0.07244,
     axis: [0, 0.7071068, 0.7071068], position: [0, -0.05, -0.085],
     com: [-0.00717, 0.01187, 0.02705], end_point: [0, 0, 0],
     inertia: [[9.065e-5, -4.89e-6, -1.22e-5],
               [-4.89e-6, 0.0001067, 2.784e-5],
               [-1.22e-5, 2.784e-5, 6.743e-5]],
     limits_deg: [-90, 90], velocity_limit: 4.16}
  - {id: 3, mother: 2, name: RHip, joint: RHipRoll, mass: 0.1353,
     axis: [1, 0, 0], position: [0, 0, 0],
     com: [-0.01649, -0.00029, -0.00475], end_point: [0, 0, 0],
     inertia: [[2.791e-5, 4.982e-8, 5.31e-6],
               [4.982e-8, 0.0001015, 4.9e-10],
               [5.31e-6, 4.9e-10, 9.209e-5]],
     limits_deg: [-45, 25], velocity_limit: 4.16}
  - {id: 4, mother: 3, name: RThigh, joint: RHipPitch, mass: 0.39798,
     axis: [0, 1, 0], position: [0, 0, 0],
     com: [0.00131, -0.00201, -0.05386], end_point: [0, 0, -0.1],
     inertia: [[0.0016656, 4.325e-7, -8.25e-5],
               [4.325e-7, 0.001625, 3.174e-5],
               [-8.25e-5, 3.174e-5, 0.0003049]],
     limits_deg: [-100, 25], velocity_limit: 6.40}
  - {id: 5, mother: 4, name: RTibia, joint: RKneePitch, mass: 0.29706,
     axis: [0, 1, 0], position: [0, 0, -0.1],
     com: [0.00471, -0.0021, -0.04891], end_point: [0, 0, -0.10274],
     inertia: [[0.0011803, 3.054e-7, -4.02e-5],
               [3.054e-7, 0.0011293, 3.574e-5],
               [-4.02e-5, 3.574e-5, 0.0001935]],
     limits_deg: [0, 130], velocity_limit: 6.40}
  - {id: 6, mother: 5, name: RAnklePitchLink, joint: RAnklePitch, mass: 0.13892,
     axis: [0, 1, 0], position: [0, 0, -0.10274],
     com: [0.00142, -0.00028, 0.00638], end_point: [0, 0, 0],
     inertia: [[3.883e-5, -4.94e-8, -2.21e-6],
               [-4.94e-8, 7.212e-5, 6.74e-9],
               [-2.21e-6, 6.74e-9, 5.352e-5]],
     limits_deg: [-75, 45], velocity_limit: 6.40}
  - {id: 7, mother: 6, name: r_ankle, joint: RAnkleRoll, mass: 0.16304,
     axis: [1, 0, 0], position: [0, 0, 0],
     com: [0.02489, -0.0033, -0.03208], end_point: [0, 0, -0.04511],
     inertia: [[0.0002676, -5.93e-6, -0.000137],
               [-5.93e-6, 0.0006431, 1.87e-5],
               [-0.000137, 1.87e-5, 0.0005265]],
     limits_deg: [-45, 25], velocity_limit: 4.16}

  # ---------------- left leg ----------------
  - {id: 8, mother: 1, name: LPelvis, joint: LHipYawPitch, mass: 0.07244,
     axis: [0, 0.7071068, -0.707107], position: [0, 0.05, -0.085],
     com: [-0.00717, -0.01187, 0.02705], end_point: [0, 0, 0],
     inertia: [[9.065e-5, -4.89e-6, -1.22e-5],
               [-4.89e-6, 0.0001067, 2.784e-5],
               [-1.22e-5, 2.784e-5, 6.743e-5]],
     limits_deg: [-90, 90], velocity_limit: 4.16}
  - {id: 9, mother: 8, name: LHip, joint: LHipRoll, mass: 0.1353,
     axis: [1, 0, 0], position: [0, 0, 0],
     com: [-0.01649, 0.00029, -0.00475], end_point: [0, 0, 0],
     inertia: [[2.791e-5, 4.982e-8, 5.31e-6],
               [4.982e-8, 0.0001015, 4.9e-10],
               [5.31e-6, 4.9e-10, 9.209e-5]],
     limits_deg: [-25, 45], velocity_limit: 4.16}
  - {id: 10, mother: 9, name: LThigh, joint: LHipPitch, mass: 0.39798,
     axis: [0, 1, 0], position: [0, 0, 0],
     com: [0.00131, 0.00201, -0.05386], end_point: [0, 0, -0.1],
     inertia: [[0.0016656, 4.325e-7, -8.25e-5],
               [4.325e-7, 0.001625, 3.174e-5],
               [-8.25e-5, 3.174e-5, 0.0003049]],
     limits_deg: [-100, 25], velocity_limit: 6.40}
  - {id: 11, mother: 10, name: LTibia, joint: LKneePitch, mass: 0.29706,
     axis: [0, 1, 0], position: [0, 0, -0.1],
     com: [0.00471, 0.0021, -0.04891], end_point: [0, 0, -0.10274],
     inertia: [[0.0011803, 3.054e-7, -4.02e-5],
               [3.054e-7, 0.0011293, 3.574e-5],
               [-4.02e-5, 3.574e-5, 0.0001935]],
     limits_deg: [0, 130], velocity_limit: 6.40}
  - {id: 12, mother: 11, name: LAnklePitchLink, joint: LAnklePitch, mass: 0.13892,
     axis: [0, 1, 0], position: [0, 0, -0.10274],
     com: [0.00142, 0.00028, 0.00638], end_point: [0, 0, 0],
     inertia: [[3.883e-5, -4.94e-8, -2.21e-6],
               [-4.94e-8, 7.212e-5, 6.74e-9],
               [-2.21e-6, 6.74e-9, 5.352e-5]],
     limits_deg: [-75, 45], velocity_limit: 6.40}
  - {id: 13, mother: 12, name: l_ankle, joint: LAnkleRoll, mass: 0.16304,
     axis: [1, 0, 0], position: [0, 0, 0],
     com: [0.02489, 0.0033, -0.03208], end_point: [0, 0, -0.04511],
     inertia: [[0.0002676, -5.93e-6, -0.000137],
               [-5.93e-6, 0.0006431, 1.87e-5],
               [-0.000137, 1.87e-5, 0.0005265]],
     limits_deg: [-25, 45], velocity_limit: 4.16}

  # ---------------- head ----------------
  - {id: 14, mother: 1, name: Neck, joint: HeadYaw, mass: 0.05959,
     axis: [0, 0, 1], position: [0, 0, 0.1265],
     com: [-0.00003, 0.00018, -0.02573], end_point: [0, 0, 0],
     inertia: [[6.223e-5, 4.2e-10, 7.448e-8],
               [4.2e-10, 6.324e-5, 1.042e-7],
               [7.448e-8, 1.042e-7, 5.495e-6]],
     limits_deg: [-120, 120], velocity_limit: 8.27}
  - {id: 15, mother: 14, name: Head, joint: HeadPitch, mass: 0.47671,
     axis: [0, 1, 0], position: [0, 0, 0],
     com: [0.00383, -0.00093, 0.05156], end_point: [0, 0, 0.04],
     inertia: [[0.002089, 5.491e-6, 0.0001134],
               [5.491e-6, 0.0019322, -2.8e-5],
               [0.0001134, -2.8e-5, 0.0008226]],
     limits_deg: [-45, 45], velocity_limit: 7.19}

  # ---------------- right arm ----------------
  - {id: 16, mother: 1, name: RShoulder, joint: RShoulderPitch, mass: 0.06984,
     axis: [0, 1, 0], position: [0, -0.098, 0.1],
     com: [-0.00178, 0.02507, 0.00019], end_point: [0, 0, 0],
     inertia: [[7.102e-5, -2.02e-6, -1.71e-8],
               [-2.02e-6, 1.405e-5, -4.41e-8],
               [-1.71e-8, -4.41e-8, 7.314e-5]],
     limits_deg: [-120, 120], velocity_limit: 8.27}
  - {id: 17, mother: 16, name: RBicep, joint: RShoulderRoll, mass: 0.12166,
     axis: [0, 0, 1], position: [0, 0, 0],
     com: [0.002067, -3.88e-3, 0.00362], end_point: [0.09, 0, 0],
     inertia: [[5.932e-5, -1.94e-6, 1.565e-5],
               [-1.94e-6, 0.0002022, -3.69e-6],
               [1.565e-5, -3.69e-6, 0.0001842]],
     limits_deg: [-95, 0], velocity_limit: 7.19}
  - {id: 18, mother: 17, name: RElbow, joint: RElbowYaw, mass: 0.05959,
     axis: [1, 0, 0], position: [0.09, 0, 0],
     com: [-0.02573, 0.00001, -0.0002], end_point: [0, 0, 0],
     inertia: [[5.495e-6, -2.24e-8, -6.77e-8],
               [-2.24e-8, 6.225e-5, 5.59e-9],
               [-6.77e-8, 5.59e-9, 6.323e-5]],
     limits_deg: [-120, 120], velocity_limit: 8.27}
  - {id: 19, mother: 18, name: RForeArm, joint: RElbowRoll, mass: 0.112,
     axis: [0, 0, 1], position: [0, 0, 0],
     com: [0.06992, -0.00096, -0.00114], end_point: [0.12855, 0, -0.0159],
     inertia: [[5.395e-5, 5.382e-6, 3.561e-6],
               [-2.16e-6, 0.0002308, -4.72e-8],
               [-5.47e-6, -4.72e-8, 0.0002279]],
     limits_deg: [0, 90], velocity_limit: 7.19}

  # ---------------- left arm ----------------
  - {id: 20, mother: 1, name: LShoulder, joint: LShoulderPitch, mass: 0.06984,
     axis: [0, 1, 0], position: [0, 0.098, 0.1],
     com: [-0.00178, -0.02507, 0.00019], end_point: [0, 0, 0],
     inertia: [[7.102e-5, -2.02e-6, -1.71e-8],
               [-2.02e-6, 1.405e-5, -4.41e-8],
               [-1.71e-8, -4.41e-8, 7.314e-5]],
     limits_deg: [-120, 120], velocity_limit: 8.27}
  - {id: 21, mother: 20, name: LBicep, joint: LShoulderRoll, mass: 0.12166,
     axis: [0, 0, 1], position: [0, 0, 0],
     com: [2.07e-3, 0.00388, 0.00362], end_point: [0.09, 0, 0],
     inertia: [[5.932e-5, -1.94e-6, 1.565e-5],
               [-1.94e-6, 0.0002022, -3.69e-6],
               [1.565e-5, -3.69e-6, 0.0001842]],
     limits_deg: [0, 95], velocity_limit: 7.19}
  - {id: 22, mother: 21, name: LElbow, joint: LElbowYaw, mass: 0.05959,
     axis: [1, 0, 0], position: [0.09, 0, 0],
     com: [-0.02573, -0.00001, -0.0002], end_point: [0, 0, 0],
     inertia: [[5.495e-6, -2.24e-8, -6.77e-8],
               [-2.24e-8, 6.225e-5, 5.59e-9],
               [-6.77e-8, 5.59e-9, 6.323e-5]],
     limits_deg: [-120, 120], velocity_limit: 8.27}
  - {id: 23, mother: 22, name: LForeArm, joint: LElbowRoll, mass: 0.112,
     axis: [0, 0, 1], position: [0, 0, 0],
     com: [0.06992, -0.00096, -0.00114], end_point: [0.12855, 0, -0.0159],
     inertia: [[5.395e-5, 5.382e-6, 3.561e-6],
               [-2.16e-6, 0.0002308, -4.72e-8],
               [-5.47e-6, -4.72e-8, 0.0002279]],
     limits_deg: [-90, 0], velocity_limit: 7.19}

# Named frames (contract): the end points of bodies 7, 13 (soles) and 15 (head, x = gaze).
frames:
  r_sole: {body: 7, placement: [0, 0, -0.04511]}
  l_sole: {body: 13, placement: [0, 0, -0.04511]}
  head: {body: 15, placement: [0, 0, 0.04]}

# Sole rectangle in the sole frame (x forward, y left; m). Source: B-Human
# Config/Robots/Default/robotDimensions.cfg (soleToFrontEdgeLength 110, soleToBackEdgeLength 50,
# soleToInnerEdgeLength 38.78, soleToOuterEdgeLength 50.02 mm). "inner" faces the other foot.
sole:
  front: 0.110
  back: 0.050
  inner: 0.03878
  outer: 0.05002

# Foot force sensors (FSR) in the sole frame (x, y; m), 4 per foot, in LoLA's order
# FL, FR, RL, RR. Source: Aldebaran doc "FSR" page (doc.aldebaran.com/1-14/family/robots/
# fsr_robot.html), identical to B-Human robotDimensions.cfg left/rightFsrPositions.
fsr:
  left:  [[0.07025, 0.0299], [0.07025, -0.0231], [-0.03025, 0.0299], [-0.02965, -0.0191]]
  right: [[0.07025, 0.0231], [0.07025, -0.0299], [-0.03025, 0.0191], [-0.02965, -0.0299]]

# LHipYawPitch and RHipYawPitch share one motor on the real NAO. With the seed's axes (mirror
# images through the sagittal plane) equal angles give mirror-symmetric motion; the IK enforces
# q[LHipYawPitch] == q[RHipYawPitch] as a hard equality when this is true.
couple_hip_yaw_pitch: true
