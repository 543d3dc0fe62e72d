# The runtime image, from the project's own build: no base image, no
# registry. `scripts/build-images` stages rootfs/ — the release binaries
# swarm, robot-node and sim-world, exactly the shared libraries `ldd` lists
# for them, and configs/ — and builds this file with the staging folder as
# its context.
FROM scratch
LABEL org.coverage-swarm.image="1"
COPY rootfs/ /
ENV PATH=/usr/local/bin
WORKDIR /
CMD ["swarm", "--help"]
