# Simulator, controller and recorder of one base, each in its own container on the host network
# (or, with the profile suite, all three in one process: see the end).
#   docker compose -f docker/compose.yaml up --build
# Drive it from the host or another container: ros2 run teleop_twist_keyboard teleop_twist_keyboard
x-omnibase: &omnibase
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: omnibase:latest
  network_mode: host
  ipc: host
  environment:
    ROS_DOMAIN_ID: ${ROS_DOMAIN_ID:-0}

services:
  simulator:
    <<: *omnibase
    command: ros2 run omnibase_sim simulator --ros-args --params-file /omnibase/ros2_ws/install/omnibase_sim/share/omnibase_sim/config/simulator.yaml
  controller:
    <<: *omnibase
    command: ros2 run omnibase_control controller --ros-args --params-file /omnibase/ros2_ws/install/omnibase_control/share/omnibase_control/config/controller.yaml
    depends_on: [simulator]
  recorder:
    <<: *omnibase
    command: ros2 run omnibase_bag recorder --ros-args -p output:=/runs/omnibase
    volumes:
      - ../runs:/runs
    depends_on: [simulator]
  # The same three nodes in one process and one executor instead (no round trip between them):
  #   docker compose -f docker/compose.yaml --profile suite up suite
  suite:
    <<: *omnibase
    profiles: [suite]
    command: >-
      ros2 run omnibase_bringup suite --nodes simulator controller recorder --ros-args
      --params-file /omnibase/ros2_ws/install/omnibase_sim/share/omnibase_sim/config/simulator.yaml
      --params-file /omnibase/ros2_ws/install/omnibase_control/share/omnibase_control/config/controller.yaml
      -p recorder:output:=/runs/omnibase
    volumes:
      - ../runs:/runs
