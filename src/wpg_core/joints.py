"""NAO's 22 joints in the interface's order (docs/interfaces.md), and its 8 foot force sensors:
the one list of each."""

#: bodies 2...23 of Appendix E, with NAO's names
JOINT_NAMES: tuple[str, ...] = (
    "RHipYawPitch",
    "RHipRoll",
    "RHipPitch",
    "RKneePitch",
    "RAnklePitch",
    "RAnkleRoll",
    "LHipYawPitch",
    "LHipRoll",
    "LHipPitch",
    "LKneePitch",
    "LAnklePitch",
    "LAnkleRoll",
    "HeadYaw",
    "HeadPitch",
    "RShoulderPitch",
    "RShoulderRoll",
    "RElbowYaw",
    "RElbowRoll",
    "LShoulderPitch",
    "LShoulderRoll",
    "LElbowYaw",
    "LElbowRoll",
)

#: NAO's 8 FSRs in LoLA's order: left foot front-left, front-right, rear-left, rear-right, then
#: the right foot
FSR_NAMES: tuple[str, ...] = tuple(f"{f}Fsr{k}" for f in "LR" for k in ("FL", "FR", "RL", "RR"))

#: the sole frames of the model (contract: the end points of bodies 7 and 13), by side
SOLE_FRAME: dict[str, str] = {"right": "r_sole", "left": "l_sole"}
