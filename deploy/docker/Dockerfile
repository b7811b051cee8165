# buckrl images: a build stage with the packages buckrl.sh installs, and a runtime stage with
# only the libraries the binaries link, gnuplot, openssl, the binaries and deploy/.
# Built from the repository root:  docker build -f deploy/docker/Dockerfile -t buckrl .
# (Works with the classic builder of Debian 12's docker.io 20.10; no BuildKit features.)

FROM debian:12 AS build
# The package list lives in buckrl.sh alone; copied first so this layer is cached until it changes.
COPY buckrl.sh /src/buckrl.sh
RUN /src/buckrl.sh deps build tools && rm -rf /var/lib/apt/lists/*
# One COPY (and .dockerignore) for the sources: with the vfs storage driver every layer is a full
# copy of the file system.
COPY . /src
# The runtime packages are the ones owning the shared libraries the binaries load, plus the
# programs buckrl runs: derived here, so there is no second list to keep in step.
RUN cmake -S /src -B /build -DCMAKE_BUILD_TYPE=Release >/dev/null \
 && cmake --build /build --parallel "$(nproc)" --target buckrl buckrl-learner buckrl-actor \
 && mkdir -p /out/bin \
 && cp /build/bin/buckrl /build/bin/buckrl-learner /build/bin/buckrl-actor /out/bin/ \
 && rm -rf /build \
 && /src/deploy/docker/runtime-packages.sh /out/bin/* > /out/runtime-packages \
 && /src/buckrl.sh packages tools >> /out/runtime-packages \
 && cat /out/runtime-packages

FROM debian:12
COPY --from=build /out/runtime-packages /tmp/runtime-packages
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
    $(cat /tmp/runtime-packages) >/dev/null \
 && rm -rf /var/lib/apt/lists/* /tmp/runtime-packages \
 && useradd --uid 1000 --user-group --create-home buckrl \
 && mkdir -p /runs && chown buckrl:buckrl /runs
COPY --from=build /out/bin/ /opt/buckrl/bin/
COPY --from=build /src/deploy /opt/buckrl/deploy
ENV PATH=/opt/buckrl/bin:$PATH BUCKRL_DATA_DIR=/opt/buckrl/deploy
USER buckrl
WORKDIR /runs
CMD ["buckrl", "--help"]
