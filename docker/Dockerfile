# Inhabit server image. Build from the repository root:
#   docker build -f docker/Dockerfile -t inhabit .
# The build stage uses the same script and the same preset as the README and .ci/run.
FROM debian:bookworm AS build
WORKDIR /src
COPY docker/install-deps.sh docker/install-deps.sh
RUN bash docker/install-deps.sh
COPY . .
RUN cmake --workflow --preset release

FROM debian:bookworm-slim AS runtime
# Runtime libraries only: the same list as the build stage would be simpler but ~3 GB larger.
RUN apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
      libfastrtps2.9 libfastcdr1 libassimp5 libfcl0.7 libccd2 libgmp10 libmpfr6 \
      libtorch1.13 libopenblas0-pthread libspdlog1.10 libfmt9 libcpp-httplib0.11 ca-certificates \
    && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/build/release/bin/ /opt/inhabit/bin/
COPY --from=build /src/models/ /opt/inhabit/models/
COPY --from=build /src/data/ /opt/inhabit/data/
COPY docker/fastdds-udp.xml docker/fastdds-shm.xml docker/inhabitd.toml /opt/inhabit/etc/
ENV PATH=/opt/inhabit/bin:$PATH
WORKDIR /opt/inhabit
CMD ["inhabitd", "--config", "/opt/inhabit/etc/inhabitd.toml"]
