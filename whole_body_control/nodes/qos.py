"""QoS of the streams between robot and controller.

Real time: the newest sample is what matters, and a reliable reader over a lossy link (Wi-Fi)
holds every later sample back until a lost one is repaired, which with Fast DDS's default
heartbeat can take seconds: the controller then halts on "stale" input that was on its way.  So
in real time the readers of base_pose, joint_states and the commands are best effort (they match
reliable writers; nothing else changes).  Lockstep and bag replay need every tick: reliable, deep.

Goals are reliable (a goal sent once must arrive) but in real time only the newest is kept: a
goal topic at motion-capture rates (a tracked object, 120-3000 Hz) then costs the controller
one goal per callback it gets to, not a queue that grows while it ticks (issue 25).
"""

from __future__ import annotations

from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = ["LOCKSTEP_DEPTH", "RECORD_ALL", "RELIABLE_DEEP", "goal_qos", "stream_qos",
           "writer_qos"]

#: Every message, even from a bag replayed faster than real time.
RELIABLE_DEEP = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)

#: Samples a lockstep writer keeps for a reader that has not acknowledged them: 200 s of a
#: 100 Hz run, which a recorder stopped or starved for a while catches up on (a lockstep run
#: goes as fast as it computes, and a 1000-sample history lost the oldest messages of a bag).
#: The history grows only as far as it is used.  ``lockstep.ack_window`` bounds the rest.
LOCKSTEP_DEPTH = 20000

#: A recorder's readers: reliable, and no sample is dropped from its queue to make room: a full
#: queue refuses the sample, which the writer then keeps and repairs later.  So an acknowledged
#: sample is in the recorder's hands, and a lockstep run that waits for acknowledgements
#: (``lockstep.ack_window``) loses nothing to a recorder that falls behind.
RECORD_ALL = QoSProfile(depth=1000, history=HistoryPolicy.KEEP_ALL,
                        reliability=ReliabilityPolicy.RELIABLE)


def stream_qos(*, lockstep: bool, reliable: bool) -> QoSProfile:
    """Reader QoS of a robot/controller stream: reliable in lockstep or when asked for."""
    if lockstep or reliable:
        return RELIABLE_DEEP
    return QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.BEST_EFFORT)


def writer_qos(*, lockstep: bool) -> QoSProfile:
    """Writer QoS of the robot's and controller's streams: reliable, deep; in lockstep deep
    enough for a recorder that falls behind (:data:`LOCKSTEP_DEPTH`)."""
    if lockstep:
        return QoSProfile(depth=LOCKSTEP_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
    return RELIABLE_DEEP


def goal_qos(*, lockstep: bool) -> QoSProfile:
    """Reader QoS of ``goal_pose`` and ``goal_twist``: every goal in lockstep, the newest in
    real time (module doc)."""
    if lockstep:
        return RELIABLE_DEEP
    return QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE)
