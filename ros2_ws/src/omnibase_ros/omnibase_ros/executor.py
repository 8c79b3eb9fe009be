"""A single-threaded executor that builds its wait set once: every omnibase executable spins one.

rclpy's SingleThreadedExecutor gathers every entity of every node, enters each handle and builds a
new wait set for each wait, and handles one callback per wait: with the simulator, the
controller, the scenario player and the recorder in one process (about 100 entities) that took
2.7 ms per wake-up here, several times a lockstep control period, and a controller of its own on
sim time (1,200 wake-ups/s at 200 Hz) spent a third of its CPU there.  This executor, like
rclcpp's StaticSingleThreadedExecutor, keeps the entities and the wait set until a node adds or
removes one (rclpy then calls :meth:`wake`), runs every callback one wait made ready, and waits
on the services and the QoS events every :data:`OCCASIONAL_PERIOD_NS` only.  Callbacks run as
rclpy runs them (a subscription's message, a service's request and response, a timer after
``call_timer``, a client's future); QoS events and coroutines run as tasks, as rclpy runs them.
"""
from __future__ import annotations

import threading
import time
from contextlib import ExitStack
from dataclasses import dataclass, field
from typing import Any

from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.waitable import NumberOfEntities
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.subscription import Subscription
from rclpy.utilities import timeout_sec_to_nsec


OCCASIONAL_PERIOD_NS = 10_000_000
"""Services (the parameter services of every node, the simulator's pause, resume, step and reset)
and waitables (the QoS event handlers of every publisher and subscription: incompatible QoS, lost
messages) join a wait at most this often (ns of wall time), and whenever the wait before came back
empty: they are rare, and the 30 services and 40 waitables of the four nodes cost more to add to
every wait than the rest of it.  A wait without them ends by then, so a request waits at most this
long."""


_FREQUENT = ('guard_condition', 'timer', 'subscription', 'client')
"""The kinds of entity in every wait."""


@dataclass
class _Plan:
    """The entities waited on and the wait set, valid until the nodes' entities change."""

    handles: ExitStack
    wait_set: Any
    subscriptions: dict[int, Any] = field(default_factory=dict)
    timers: dict[int, Any] = field(default_factory=dict)
    services: dict[int, Any] = field(default_factory=dict)
    clients: dict[int, Any] = field(default_factory=dict)
    guards: dict[int, Any] = field(default_factory=dict)
    waitables: list[Any] = field(default_factory=list)


class StaticSingleThreadedExecutor(SingleThreadedExecutor):
    """SingleThreadedExecutor with a wait set kept while the entities stay the same."""

    def __init__(self, *, context: Any = None) -> None:
        super().__init__(context=context)
        self._plan: _Plan | None = None  # used and released on the executor's thread only
        self._stale = False  # the nodes' entities changed: release the plan and build another before the next wait
        self._calling: int | None = None  # threading.get_ident() of the thread running this wait's callbacks
        self._next_occasional_ns = 0  # time.monotonic_ns() from which a wait includes services and waitables

    def wake(self) -> None:
        """A node added or removed an entity: rebuild the wait set before the next wait."""
        self._entities_changed()
        super().wake()

    def add_node(self, node: Any) -> bool:
        self._entities_changed()
        return super().add_node(node)

    def remove_node(self, node: Any) -> None:
        self._entities_changed()
        super().remove_node(node)

    def _entities_changed(self) -> None:
        """Rebuild before the next wait; from a callback, release the plan now: an entity the
        callback destroyed goes at once, as with rclpy's executor (a subscription swapped for one
        of another type on the same topic needs the old one gone), and this wait's other
        callbacks wait for the next one."""
        self._stale = True
        if self._calling == threading.get_ident():
            self._release()

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        self._release()
        return super().shutdown(timeout_sec)

    def _release(self) -> None:
        if self._plan is not None:
            self._plan.handles.close()
            self._plan = None

    def _build(self) -> _Plan:
        self._release()
        nodes = self.get_nodes()

        def executable(entities: Any) -> list[Any]:
            return [entity for entity in entities if entity.callback_group.can_execute(entity)]

        entities = {kind: [e for node in nodes for e in executable(getattr(node, kind))]
                    for kind in ('subscriptions', 'timers', 'services', 'clients', 'guards')}
        entities['guards'] += [self._guard]
        handles = ExitStack()
        for kind in entities.values():
            for entity in kind:
                handles.enter_context(entity.handle)
        waitables = [w for node in nodes for w in executable(node.waitables)]
        count = NumberOfEntities(len(entities['subscriptions']), len(entities['guards']), len(entities['timers']),
                                 len(entities['clients']), len(entities['services']))
        for waitable in waitables:
            handles.enter_context(waitable)
            count += waitable.get_num_entities()
        handles.enter_context(self._context.handle)
        wait_set = _rclpy.WaitSet(count.num_subscriptions, count.num_guard_conditions, count.num_timers,
                                  count.num_clients, count.num_services, count.num_events, self._context.handle)
        plan = _Plan(handles, wait_set, waitables=waitables)
        for kind, by_pointer in (('subscriptions', plan.subscriptions), ('timers', plan.timers),
                                 ('services', plan.services), ('clients', plan.clients), ('guards', plan.guards)):
            for entity in entities[kind]:
                by_pointer[entity.handle.pointer] = entity
        return plan

    def spin_once(self, timeout_sec: float | None = None) -> None:
        """Wait up to ``timeout_sec`` for work, then run every callback that became ready."""
        if self._tasks:
            self._run_tasks()
        if self._plan is None or self._stale:
            self._stale = False
            self._plan = self._build()  # releases the entities of the old plan: a destroyed one goes now
        plan = self._plan
        wait_set = plan.wait_set
        wait_set.clear_entities()
        for handle_owner in plan.subscriptions.values():
            wait_set.add_subscription(handle_owner.handle)
        for handle_owner in plan.guards.values():
            wait_set.add_guard_condition(handle_owner.handle)
        for handle_owner in plan.timers.values():
            wait_set.add_timer(handle_owner.handle)
        for handle_owner in plan.clients.values():
            wait_set.add_client(handle_owner.handle)
        timeout_ns = timeout_sec_to_nsec(timeout_sec)
        now = time.monotonic_ns()
        occasional = now >= self._next_occasional_ns
        if occasional:
            self._next_occasional_ns = now + OCCASIONAL_PERIOD_NS
            for handle_owner in plan.services.values():
                wait_set.add_service(handle_owner.handle)
            for waitable in plan.waitables:
                waitable.add_to_wait_set(wait_set)
        elif timeout_ns < 0 or timeout_ns > self._next_occasional_ns - now:
            timeout_ns = self._next_occasional_ns - now
        wait_set.wait(timeout_ns)
        if not self._context.ok():
            raise ExternalShutdownException()
        guards, timers, subscriptions, clients = (wait_set.get_ready_entities(kind) for kind in _FREQUENT)
        services = wait_set.get_ready_entities('service')
        if not (occasional or guards or timers or subscriptions or clients):
            self._next_occasional_ns = 0  # nothing came: the next wait, with everything, may block
        self._calling = threading.get_ident()
        try:
            self._call(plan, wait_set if occasional else None, guards, timers, subscriptions, clients, services)
        finally:
            self._calling = None

    def _call(self, plan: _Plan, events: Any, guards: list[int], timers: list[int], subscriptions: list[int],
              clients: list[int], services: list[int]) -> None:
        """Run the callbacks one wait made ready (QoS events: ``events`` is the wait set, else None),
        until a callback changes the entities."""
        for waitable in plan.waitables if events is not None else ():  # run as tasks, as rclpy does
            if waitable.is_ready(events):
                self.create_task(waitable.execute, waitable.take_data())
        for pointer in guards:
            guard = plan.guards[pointer]
            if guard is self._guard:
                self._stale = True  # a node was added or removed: rebuild
            elif guard.callback is not None:
                guard.callback()
        for pointer in timers:
            if self._plan is not plan:
                return
            timer = plan.timers[pointer]
            if timer.handle.is_timer_ready():
                timer.handle.call_timer()
                timer.callback()
        for pointer in subscriptions:
            if self._plan is not plan:
                return
            self._take_and_call(plan.subscriptions[pointer])
        for pointer in clients:
            if self._plan is not plan:
                return
            client = plan.clients[pointer]
            header, response = client.handle.take_response(client.srv_type.Response)
            if header is not None:
                try:
                    future = client.get_pending_request(header.request_id.sequence_number)
                except KeyError:  # the request was cancelled
                    continue
                future._set_executor(self)
                future.set_result(response)
        for pointer in services:
            if self._plan is not plan:
                return
            service = plan.services[pointer]
            request, header = service.handle.service_take_request(service.srv_type.Request)
            if header is not None:
                service.send_response(service.callback(request, service.srv_type.Response()), header)

    def _run_tasks(self) -> None:
        """Run the tasks (QoS events, coroutines, futures' done callbacks) as rclpy's loop does,
        without its wait: that one would take entities out of turn and keep their handles."""
        with self._tasks_lock:
            tasks = list(self._tasks)
        for task, _, _ in reversed(tasks):
            if not task.executing() and not task.done():
                task()
                if task.exception() is not None:
                    raise task.exception()
        with self._tasks_lock:
            self._tasks = [entry for entry in self._tasks if not entry[0].done() and not entry[0].cancelled()]

    @staticmethod
    def _take_and_call(subscription: Subscription) -> None:
        taken = subscription.handle.take_message(subscription.msg_type, subscription.raw)
        if taken is None:
            return
        if subscription._callback_type is Subscription.CallbackType.MessageOnly:
            subscription.callback(taken[0])
        else:
            subscription.callback(*taken)
