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
# The product's programs only: test peers, fuzz targets and benchmarks stay in the build stage
# (inhabit-cyclone-listen would not even start here: libddsc is a build dependency).
COPY --from=build /src/build/release/bin/inhabitd /src/build/release/bin/inhabit \
     /src/build/release/bin/inhabit-demo /src/build/release/bin/inhabit-view \
     /src/build/release/bin/inhabit-dataset /src/build/release/bin/inhabit-train \
     /src/build/release/bin/inhabit-eval /src/build/release/bin/inhabit-primitives /opt/inhabit/bin/
COPY --from=build /src/models/ /opt/inhabit/models/
COPY --from=build /src/data/ /opt/inhabit/data/
COPY docker/fastdds-udp.xml docker/fastdds-shm.xml docker/inhabitd.toml /opt/inhabit/etc/
# Not root: the server reads its scenes and models and writes only its cache, which lives in a
# volume (compose.yaml) so navmeshes and SDFs survive a restart. A fresh named volume takes this
# folder's owner.
RUN useradd --system --uid 10001 --home-dir /var/cache/inhabit --shell /usr/sbin/nologin inhabit \
    && mkdir -p /var/cache/inhabit && chown inhabit:inhabit /var/cache/inhabit
ENV PATH=/opt/inhabit/bin:$PATH INHABIT_CACHE_DIR=/var/cache/inhabit \
    FASTRTPS_DEFAULT_PROFILES_FILE=/opt/inhabit/etc/fastdds-udp.xml
VOLUME /var/cache/inhabit
USER inhabit
WORKDIR /opt/inhabit
# Healthy when a client on the same domain gets the server's heartbeat and all topics match.
HEALTHCHECK --interval=10s --timeout=10s --start-period=60s --retries=3 \
    CMD ["inhabit", "--timeout", "5", "status"]
CMD ["inhabitd", "--config", "/opt/inhabit/etc/inhabitd.toml"]
