"""rclpy QoS profiles to and from :class:`omnibase_bag.offered_qos.QosProfile`, chosen as rosbag2 chooses.

The recorder asks for reliable delivery unless a publisher offers only best effort, and for
transient-local durability only when every publisher offers it (rosbag2's
``adapt_request_to_offers``); replay offers what the recorded publishers offered when they agree.
"""
from __future__ import annotations

from collections.abc import Sequence

from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy

from .offered_qos import QosProfile

__all__ = ['from_rclpy', 'publisher_qos', 'subscription_qos']


def from_rclpy(profile: QoSProfile) -> QosProfile:
    """An offered profile as the graph reports it (``get_publishers_info_by_topic``)."""
    return QosProfile(
        history=HistoryPolicy(profile.history).name.lower(),
        depth=int(profile.depth),
        reliability=ReliabilityPolicy(profile.reliability).name.lower(),
        durability=DurabilityPolicy(profile.durability).name.lower(),
        deadline_ns=profile.deadline.nanoseconds,
        lifespan_ns=profile.lifespan.nanoseconds,
        liveliness=LivelinessPolicy(profile.liveliness).name.lower(),
        liveliness_lease_duration_ns=profile.liveliness_lease_duration.nanoseconds,
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


def subscription_qos(offers: Sequence[QosProfile], depth: int) -> QoSProfile:
    """A subscription compatible with every offer that still gets reliable delivery when it can.

    Without offers (no publisher yet): reliable and volatile, rosbag2's default request.
    """
    reliable = all(offer.reliability == 'reliable' for offer in offers)
    latched = bool(offers) and all(offer.durability == 'transient_local' for offer in offers)
    return _profile(reliable, latched, depth)


def publisher_qos(offers: Sequence[QosProfile], depth: int) -> QoSProfile:
    """The recorded publishers' reliability and durability when they agree, else reliable volatile."""
    kinds = {(offer.reliability, offer.durability) for offer in offers}
    if len(kinds) == 1:
        reliability, durability = kinds.pop()
        return _profile(reliability != 'best_effort', durability == 'transient_local', depth)
    return _profile(True, False, depth)


def _profile(reliable: bool, latched: bool, depth: int) -> QoSProfile:
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
