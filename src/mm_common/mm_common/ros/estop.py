"""The emergency stop every actuator-commanding node honours: ``/estop`` latch and ``~/rearm``.

``/estop`` is std_msgs/Bool, reliable and transient local (:func:`mm_common.topics.latched_qos`),
so a node started after the stop was raised still receives it. The latch (:class:`EstopLatch`,
ROS-free) is

* **engaged** by ``true`` (at once: the node's next control tick commands its safe state);
* **released** only by ``false`` received after the last ``true`` *and then* a call of the
  node's ``~/rearm`` service (std_srvs/Trigger). A rearm before that ``false`` is refused with
  the reason; a ``true`` after the ``false`` needs a new ``false``. A flapping e-stop therefore
  never restarts motion by itself.

:class:`Estop` is the node side, one call in a node's constructor::

    self._estop = Estop(self)                 # /estop subscription + ~/rearm service
    ...
    if self._estop.engaged:                    # in the control tick
        command the safe state
    values.update(self._estop.diagnostics())   # estop, estop_engagements, estop_release_seen

Its callbacks run on the node's executor; ``engaged`` is a plain attribute read, so a node whose
tick runs on another thread (the sim bridge's stepping thread) reads it there without a lock.
Which safe state each node commands is in docs/fault_handling.md.
"""
from __future__ import annotations

import threading
from collections.abc import Callable


class EstopLatch:
    """The e-stop state machine (ROS-free): true engages, false then :meth:`rearm` releases."""

    def __init__(self) -> None:
        self.engaged = False
        #: a false arrived after the last true (a rearm is now accepted)
        self.release_seen = False
        self.engagements = 0
        self.rearms = 0
        self.refused_rearms = 0
        self._lock = threading.Lock()

    def on_message(self, value: bool) -> bool:
        """One /estop sample. Returns True when it engaged the latch (it was not engaged)."""
        with self._lock:
            if value:
                newly = not self.engaged
                self.engaged = True
                self.release_seen = False
                if newly:
                    self.engagements += 1
                return newly
            if self.engaged:
                self.release_seen = True
            return False

    def rearm(self) -> tuple[bool, str]:
        """The ``~/rearm`` request: (accepted, reason)."""
        with self._lock:
            if not self.engaged:
                return True, 'not engaged: nothing to re-arm'
            if not self.release_seen:
                self.refused_rearms += 1
                return False, '/estop is still true: publish false on /estop, then re-arm'
            self.engaged = False
            self.release_seen = False
            self.rearms += 1
            return True, 're-armed: commands resume'

    def diagnostics(self) -> dict[str, object]:
        """The latch's /diagnostics values."""
        return {'estop': self.engaged, 'estop_release_seen': self.release_seen,
                'estop_engagements': self.engagements, 'estop_rearms': self.rearms,
                'estop_refused_rearms': self.refused_rearms}


class Estop(EstopLatch):
    """:class:`EstopLatch` fed by ``node``'s /estop subscription, released by ``~/rearm``.

    Args:
        node: the rclpy node (the service is ``<node>/rearm``).
        on_change: called with the new ``engaged`` value when it changes (executor thread).
        topic: the e-stop topic.
    """

    def __init__(self, node, on_change: Callable[[bool], None] | None = None,
                 topic: str = '/estop'):
        super().__init__()
        from std_msgs.msg import Bool
        from std_srvs.srv import Trigger
        from mm_common.topics import latched_qos
        self._node = node
        self._on_change = on_change
        self._sub = node.create_subscription(Bool, topic, self._on_msg, latched_qos())
        self._srv = node.create_service(Trigger, '~/rearm', self._on_rearm)

    def _on_msg(self, msg) -> None:
        if self.on_message(bool(msg.data)):
            self._node.get_logger().warning('/estop true: commanding the safe state until '
                                            '/estop false and ~/rearm')
            if self._on_change is not None:
                self._on_change(True)

    def _on_rearm(self, _request, response):
        was = self.engaged
        response.success, response.message = self.rearm()
        if response.success and was:
            self._node.get_logger().info('e-stop re-armed: commands resume')
            if self._on_change is not None:
                self._on_change(False)
        elif not response.success:
            self._node.get_logger().warning(f'rearm refused: {response.message}')
        return response
