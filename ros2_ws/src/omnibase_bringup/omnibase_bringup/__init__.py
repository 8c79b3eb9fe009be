"""Bring-up of the omnibase nodes: what starts several of them together.

- :mod:`omnibase_bringup.orchestration`: one closed-loop run (simulator, controller, scenario player,
  recorder), started in one process or several, connected, resumed at t = 0, driven to its end.
- :mod:`omnibase_bringup.suite`: the nodes in one process and one executor (``ros2 run omnibase_bringup suite``).
- :mod:`omnibase_bringup.demo`: the main job (``ros2 run omnibase_bringup demo``, ``./omnibase.sh demo``).
- :mod:`omnibase_bringup.regenerate`: the CI bags of ``tests/data`` (``python -m omnibase_bringup.regenerate``).
- ``launch/bringup.launch.py``: ``ros2 launch omnibase_bringup bringup.launch.py``.
"""
