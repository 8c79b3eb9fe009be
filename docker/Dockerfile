# omnibase on the official ROS 2 Jazzy image (Ubuntu 24.04, Python 3.12, system numpy/scipy).
#   docker build -f docker/Dockerfile -t omnibase .
#   docker run --rm -it omnibase ros2 run omnibase_sim simulator
#   docker run --rm -it omnibase ros2 run omnibase_bringup demo --output /tmp/run   (the main job)
FROM ros:jazzy

RUN apt-get update && apt-get install -y --no-install-recommends \
        python3-venv python3-pip python3-numpy python3-scipy python3-yaml python3-matplotlib \
        ros-jazzy-tf2-msgs ros-jazzy-teleop-twist-keyboard ros-jazzy-rosbag2-storage-mcap \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /omnibase
COPY . /omnibase
# Against the system ROS: a venv on top of /opt/ros/jazzy with the Python tools, then colcon build.
RUN ./omnibase.sh setup

COPY docker/entrypoint.sh /entrypoint.sh
ENTRYPOINT ["/entrypoint.sh"]
CMD ["bash"]
