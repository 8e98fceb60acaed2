# The suite in a container: same bootstrap as on a workstation (./uvms setup),
# main job by default. Build: docker build -t uvms .   Run: docker run --rm --ipc=host uvms
FROM python:3.11-slim-bookworm

RUN apt-get update \
    && apt-get install -y --no-install-recommends build-essential cmake git \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /opt/uvms
# Requirements first so the dependency layer is cached across source edits.
COPY requirements.txt uvms ./
COPY scripts ./scripts
COPY ros2_ws/src ./ros2_ws/src
COPY tests ./tests
COPY pytest.ini ./
RUN UVMS_PYTHON=python3.11 ./uvms setup

# Fast DDS uses shared memory between processes of one container; across
# containers run with --ipc=host, or give every container this profile-free
# UDP-only transport: -e FASTDDS_BUILTIN_TRANSPORTS=UDPv4
ENTRYPOINT ["./uvms"]
CMD ["run", "--no-setup"]
