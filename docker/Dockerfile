# Quell in a container: `quell serve` (REST, dashboard, DDS) as a non-root user.
#
#   docker build -f docker/Dockerfile -t quell .        (from the repository root)
#   docker compose -f docker/compose.yaml up            (quell + the example DDS controller)
#
# The build stage installs exactly scripts/packages.txt, through scripts/setup.sh, the same
# script and list a developer machine and CI use (tests/packaging checks that this file names
# no package of its own). The runtime stage installs only the Debian packages that own the
# shared libraries of the installed programs, derived in the build stage by
# docker/runtime-packages.sh, so there is no second list to keep in step either.

FROM debian:bookworm AS build
WORKDIR /src
# The set-up first, so that a source change does not re-install the packages.
COPY scripts/packages.txt scripts/setup.sh scripts/web-setup.sh scripts/
COPY web/package.json web/package-lock.json web/.npmrc web/
RUN ./scripts/setup.sh --no-build \
 && rm -rf /var/lib/apt/lists/*
COPY . .
# The release preset without tests, in a build directory of its own (a build/ of the host's,
# if the ignore file was not honoured, must not be reused); web-setup.sh again in case the
# COPY replaced web/vendor/.
RUN ./scripts/web-setup.sh \
 && cmake --preset release -B /tmp/quell-build -DQUELL_BUILD_TESTS=OFF -DQUELL_BUILD_BENCH=OFF \
          -DCMAKE_INSTALL_PREFIX=/opt/quell \
 && cmake --build /tmp/quell-build -j2 \
 && cmake --install /tmp/quell-build --strip \
 && ./docker/runtime-packages.sh /opt/quell/bin/* > /opt/quell/share/quell/runtime-packages.txt

FROM debian:bookworm-slim AS runtime
COPY --from=build /opt/quell /opt/quell
COPY docker/healthcheck.sh /opt/quell/share/quell/healthcheck.sh
RUN apt-get update \
 && apt-get install -y --no-install-recommends $(cat /opt/quell/share/quell/runtime-packages.txt) \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --user-group --home-dir /var/lib/quell --no-create-home quell \
 && install -d -o quell -g quell -m 0750 /var/lib/quell
ENV PATH=/opt/quell/bin:$PATH \
    FASTRTPS_DEFAULT_PROFILES_FILE=/opt/quell/share/quell/quell_qos.xml
USER quell
WORKDIR /var/lib/quell
# Plants, jobs and results (written atomically; survive restarts).
VOLUME ["/var/lib/quell"]
EXPOSE 8080
# bash's /dev/tcp: no HTTP client package in the image only for this. (No --start-period:
# dockerfilelint 1.8 rejects options with a hyphen; five tries cover the start-up.)
HEALTHCHECK --interval=10s --timeout=3s --retries=5 \
  CMD ["/opt/quell/share/quell/healthcheck.sh", "127.0.0.1", "8080"]
# Inside the container the service must listen on all interfaces to be reachable through a
# published port; publish it on the host's loopback only (compose.yaml does), or add
# --token-file (a mounted secret) before exposing it further.
CMD ["quell", "serve", "--listen", "0.0.0.0:8080", "--data", "/var/lib/quell", \
     "--web-root", "/opt/quell/share/quell/web", "--allow-remote-without-token"]
