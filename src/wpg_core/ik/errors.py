"""The IK's error type."""


class IKError(RuntimeError):
    """The IK failed within its bounds (iterations or time); the message is one line."""


class IKTimeoutError(IKError):
    """An IK call ran past its deadline (``PrioritizedIK.solve(deadline=...)``)."""
