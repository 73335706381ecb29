# A Dockerfile that keeps a package list of its own: the checks must refuse it.
FROM debian:bookworm
COPY scripts/packages.txt scripts/setup.sh scripts/
RUN apt-get update && apt-get install -y --no-install-recommends cmake ninja-build libeigen3-dev
RUN apt-get install curl
CMD ["quell"]
