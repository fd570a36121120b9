"""``PolledSubscription``: a reader the executor never wakes for; the node takes its messages.

An rclpy subscription wakes its executor once per message: for an observer of 1 kHz streams
(the recorder) or a node that only needs the newest sample at its own rate, that wakeup, not the
message, is most of the cost. A polled subscription is a real DDS reader of the node (it shows
in ``ros2 topic info -v`` under the node's name, with its QoS), but it is not registered with the
node's executor: samples wait in the reader's history (its QoS ``depth``) until the node calls
:meth:`take` / :meth:`take_all` / :meth:`take_newest`, typically from a timer.

Lost samples (DDS's ``message_lost`` status, e.g. a best-effort sample that arrived after the
history was full) are read with :meth:`lost_count_change` instead of an event callback.

It uses rclpy's own subscription handle (``_rclpy.Subscription``, the object
``Node.create_subscription`` wraps), so message types, raw CDR and QoS behave exactly as there.
"""
from __future__ import annotations

from rclpy.event_handler import QoSSubscriptionEventType
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.qos import QoSProfile
from rclpy.type_support import check_is_valid_msg_type


class PolledSubscription:
    """A subscription of ``node`` on ``topic`` that is read by polling.

    Args:
        node: the owning rclpy node (its name is the reader's in the graph).
        msg_type: the message class.
        topic: the topic name (remapping and namespaces apply as for any subscription).
        qos: the reader's QoS; ``depth`` bounds how many samples wait between two polls.
        raw: take serialized CDR bytes instead of messages.
        lost_events: also open the ``message_lost`` status (:meth:`lost_count_change`).
    """

    def __init__(self, node, msg_type, topic: str, qos: QoSProfile, raw: bool = True,
                 lost_events: bool = False):
        check_is_valid_msg_type(msg_type)
        self.msg_type = msg_type
        self.topic = topic
        self.raw = raw
        with node.handle:
            self._handle = _rclpy.Subscription(node.handle, msg_type, topic,
                                               qos.get_c_qos_profile())
        self._lost = None
        if lost_events:
            try:
                with self._handle:
                    self._lost = _rclpy.EventHandle(
                        self._handle, QoSSubscriptionEventType.RCL_SUBSCRIPTION_MESSAGE_LOST)
            except Exception:  # noqa: BLE001 - an RMW without the event: no lost count
                self._lost = None

    def take(self):
        """The oldest waiting sample (bytes or message) or None."""
        with self._handle:
            r = self._handle.take_message(self.msg_type, self.raw)
        return None if r is None else r[0]

    def take_all(self, limit: int = 100_000) -> list:
        """Every waiting sample, oldest first (at most ``limit``)."""
        return [m for m, _info in self.take_all_with_info(limit)]

    def take_all_with_info(self, limit: int = 100_000) -> list[tuple]:
        """Every waiting sample with its message info, oldest first (at most ``limit``):
        ``(sample, info)``, ``info`` rclpy's dict (``received_timestamp`` [ns, system clock],
        ``source_timestamp``, ``publication_sequence_number``, ...)."""
        out = []
        with self._handle:
            take = self._handle.take_message
            for _ in range(limit):
                r = take(self.msg_type, self.raw)
                if r is None:
                    break
                out.append(r)
        return out

    def take_newest(self):
        """The newest waiting sample (older ones are discarded) or None."""
        newest = None
        with self._handle:
            while True:
                r = self._handle.take_message(self.msg_type, self.raw)
                if r is None:
                    return newest
                newest = r[0]

    def lost_count_change(self) -> int:
        """Samples DDS reported lost since the last call (0 without ``lost_events``)."""
        if self._lost is None:
            return 0
        try:
            with self._lost:
                info = self._lost.take_event()
        except Exception:  # noqa: BLE001 - no status to take
            return 0
        return int(getattr(info, 'total_count_change', 0) or 0) if info is not None else 0

    def destroy(self) -> None:
        """Delete the reader (idempotent)."""
        if self._lost is not None:
            self._lost.destroy_when_not_in_use()
            self._lost = None
        if self._handle is not None:
            self._handle.destroy_when_not_in_use()
            self._handle = None
