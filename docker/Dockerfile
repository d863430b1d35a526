# Stance on Debian bookworm: a build stage with the toolchain (scripts/build.sh, the build that
# ./scripts/run.sh runs), then a slim runtime stage with the server, the built viewer and the
# default figure, running as a non-root user. .dockerignore keeps local build trees out.
#   docker build -f docker/Dockerfile -t stance .
#   docker run --rm -p 8080:8080 -v stance-data:/var/lib/stance stance
# or: docker compose -f docker/compose.yaml up
FROM debian:bookworm AS build
WORKDIR /src
COPY scripts/install-deps.sh scripts/install-deps.sh
RUN ./scripts/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . .
RUN ./scripts/build.sh && rm -rf /var/lib/apt/lists/*

FROM debian:bookworm-slim
RUN apt-get update -qq \
 && apt-get install -y -qq --no-install-recommends libstdc++6 libspdlog1.10 libfmt9 curl \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --home /var/lib/stance --create-home stance
COPY --from=build /src/build/server/stance-server /usr/local/bin/stance-server
COPY --from=build /src/build/server/demo/stance-demo /usr/local/bin/stance-demo
COPY --from=build /src/build/server/figure/stance-figure /usr/local/bin/stance-figure
COPY --from=build /src/server/figures /usr/share/stance/figures
COPY --from=build /src/clients/web/dist /usr/share/stance/web
USER stance
VOLUME /var/lib/stance
EXPOSE 8080
HEALTHCHECK --interval=10s --timeout=3s --start-period=10s \
  CMD curl -fsS http://127.0.0.1:8080/healthz || exit 1
# Inside a container the server must listen on every interface for -p to reach it.
ENTRYPOINT ["stance-server", "--bind", "0.0.0.0", "--port", "8080", \
            "--data-dir", "/var/lib/stance", "--static-dir", "/usr/share/stance/web"]
